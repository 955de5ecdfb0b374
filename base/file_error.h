// The error every file reader and writer of ours throws: what() starts with the file's name,
// then says what is wrong ("robian-torso.json: actuators.x.stroke_m = -0.02: must be > 0").
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace robian {

// A file that cannot be read or is not what it should be. what() starts with the file's name.
class FileError : public std::runtime_error {
 public:
  FileError(const std::filesystem::path& path, const std::string& problem)
      : std::runtime_error(path.string() + ": " + problem), path_(path) {}
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace robian
