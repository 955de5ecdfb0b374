#include "app/support/install_paths.h"

#include <cstdlib>
#include <stdexcept>
#include <system_error>

#include "app/support/build_info.h"

namespace robian::app {
namespace fs = std::filesystem;

fs::path executable_path() {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot read /proc/self/exe: " + ec.message());
  return self;
}

fs::path resource_dir() {
  if (const char* env = std::getenv("ROBIAN_RESOURCES"); env != nullptr && *env != '\0') {
    std::error_code ec;
    if (!fs::is_directory(env, ec))
      throw std::runtime_error(std::string("ROBIAN_RESOURCES=") + env + ": not a directory");
    return fs::path(env);
  }
  const fs::path beside = executable_path().parent_path().parent_path() / "share" / "robian";
  std::error_code ec;
  if (fs::is_directory(beside, ec)) return beside.lexically_normal();
  throw std::runtime_error("cannot find the resources: " + beside.lexically_normal().string() +
                           " is not a directory and ROBIAN_RESOURCES is not set");
}

fs::path resource(std::string_view relative) { return resource_dir() / fs::path(relative); }

std::string_view version() { return kBuildVersion; }
std::string_view commit() { return kBuildCommit; }

std::string version_line(std::string_view tool) {
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on a chain of operator+.
  std::string line(tool);
  line.append(" ").append(version()).append(" (commit ").append(commit()).append(")");
  return line;
}

}  // namespace robian::app
