// The link's pre-shared key file (docs/link-protocol.md, "Authentication"): one line of 64
// hexadecimal digits, read strictly.
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "plant/link/link_protocol.h"

namespace robian::link {

Key load_key(const std::filesystem::path& path) {
  // Only a small regular file: a FIFO would block and a device such as /dev/zero never ends.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(path.string() + ": not a regular file (the key file must be one)");
  if (std::filesystem::file_size(path, ec) > 4096 || ec)
    throw std::runtime_error(path.string() + ": a key file holds one line of 64 hexadecimal digits");
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open the key file");
  std::string text;
  std::getline(in, text);
  for (std::string rest; std::getline(in, rest);)  // empty lines only, however many
    if (!rest.empty())
      throw std::runtime_error(path.string() +
                               ": a key file holds one line of 64 hexadecimal digits, then "
                               "empty lines at most");
  if (!text.empty() && text.back() == '\r')
    throw std::runtime_error(path.string() +
                             ": its line ends with a carriage return (CRLF line endings): end it with a line "
                             "feed alone");
  if (text.size() != 64)
    throw std::runtime_error(
        path.string() + ": expected 64 hexadecimal digits (32 bytes), found " + std::to_string(text.size()) +
        " characters" +
        (text.find_first_of(" \t") != std::string::npos ? " (spaces: the line holds the digits alone)" : ""));
  Key key;
  for (int i = 0; i < 32; ++i) {
    unsigned v = 0;
    for (int k = 0; k < 2; ++k) {
      const char c = text[2 * i + k];
      const int d = c >= '0' && c <= '9'   ? c - '0'
                    : c >= 'a' && c <= 'f' ? c - 'a' + 10
                    : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                           : -1;
      if (d < 0)
        throw std::runtime_error(path.string() + ": '" + std::string(1, c) + "' is not a hexadecimal digit");
      v = v * 16 + static_cast<unsigned>(d);
    }
    key.bytes[i] = static_cast<std::uint8_t>(v);
  }
  return key;
}

}  // namespace robian::link
