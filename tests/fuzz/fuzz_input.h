// What the file parsers' fuzz targets share. Each input goes through the parser as a user's file
// would (written to a regular file, read back by the loader); the properties:
//   - no crash, no out-of-bounds access, no undefined behaviour (the sanitizers);
//   - the only way to refuse is a std::exception (anything else terminates, a finding);
//   - a refusal names the file it refuses (its message holds the file's name).
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace robian::fuzz {

// A scratch directory of this process, removed at exit.
inline const std::filesystem::path& scratch() {
  // Never destroyed: the exit handler that removes the directory runs after static destructors.
  static const std::filesystem::path* dir = [] {
    auto* d = new std::filesystem::path(std::filesystem::temp_directory_path() /
                                        ("robian-fuzz-" + std::to_string(::getpid())));
    std::filesystem::create_directories(*d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(*dir, ec);
    });
    return d;
  }();
  return *dir;
}

inline std::filesystem::path write_input(const std::uint8_t* data, std::size_t size,
                                         const std::filesystem::path& path) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

// Runs `parse`; a std::exception is a clean refusal if its message names `file`, a finding
// otherwise (the message is printed, then abort()).
template <class Parse>
bool refuses_cleanly(Parse&& parse, std::string_view file) {
  try {
    parse();
    return false;
  } catch (const std::exception& e) {
    if (std::string_view(e.what()).find(file) == std::string_view::npos) {
      std::fprintf(stderr, "refusal without the file's name %.*s: %s\n", static_cast<int>(file.size()),
                   file.data(), e.what());
      std::abort();
    }
    return true;
  }
}

}  // namespace robian::fuzz
