#include "engine/text_file.h"

#include <fstream>
#include <system_error>

#include "engine/format.h"
#include "engine/network_file.h"

namespace robian {

std::string read_text_file(const std::filesystem::path& path, std::size_t limit) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw FileError(path, "cannot open for reading (no such file)");
  if (!std::filesystem::is_regular_file(status))
    throw FileError(path, "not a regular file (a directory, a FIFO or a device is not read)");
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > limit)
    throw FileError(path, cat(size, " bytes: larger than the limit of ", limit, " bytes"));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot open for reading");
  std::string text;
  text.resize(limit + 1);
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw FileError(path, "read error");
  const auto got = static_cast<std::size_t>(in.gcount());
  if (got > limit)
    throw FileError(path, cat("larger than the limit of ", limit, " bytes (it grew while read)"));
  text.resize(got);
  return text;
}

}  // namespace robian
