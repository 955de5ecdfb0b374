#include "base/text_file.h"

#include <unistd.h>

#include <fstream>
#include <system_error>

#include "base/file_error.h"
#include "base/format.h"

namespace robian {

void write_text_file(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path tmp = cat(path.string(), ".tmp.", ::getpid());  // two writers never share one
  bool written = false;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    written = static_cast<bool>(out.flush());
  }
  if (!written) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error(cat(path.string(), ": cannot write (disk full, or no permission?)"));
  }
  std::filesystem::rename(tmp, path);
}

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
  // Read by chunks up to the limit: the size above is only a hint (the file may grow while
  // read), and a buffer of the limit's size would cost every small file 64 MiB.
  std::string text;
  text.reserve(ec ? 0 : static_cast<std::size_t>(size));
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (text.size() > limit)
      throw FileError(path, cat("larger than the limit of ", limit, " bytes (it grew while read)"));
  }
  if (in.bad()) throw FileError(path, "read error");
  return text;
}

}  // namespace robian
