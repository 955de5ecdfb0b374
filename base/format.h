// Message building for exceptions: cat("tau[", j, "] = ", v) streams its arguments.
#pragma once

#include <sstream>
#include <string>

namespace robian {

template <typename... Args>
std::string cat(const Args&... args) {
  std::ostringstream out;
  out.precision(12);  // enough to show why a value is wrong, short enough to read
  (out << ... << args);
  return out.str();
}

}  // namespace robian
