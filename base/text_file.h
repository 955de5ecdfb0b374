// Reading a whole text file for a parser, safely: only a regular file (a FIFO would block, a
// device such as /dev/zero never ends), and at most `limit` bytes (checked before reading and
// while reading, in case the file grows). Throws FileError naming the file and the problem.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

namespace robian {

constexpr std::size_t kMaxTextFileBytes = std::size_t{64} << 20;  // 64 MiB: far above any real file

std::string read_text_file(const std::filesystem::path& path, std::size_t limit = kMaxTextFileBytes);

// Writes a whole text file through a temporary name of this process's beside it and a rename: the
// file is whole or as it was, and a failed write (a full disk) leaves no temporary behind. Throws
// std::runtime_error naming the file.
void write_text_file(const std::filesystem::path& path, const std::string& text);

}  // namespace robian
