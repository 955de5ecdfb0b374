#include "engine/runtime/trace.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "engine/base/format.h"

namespace robian {

TraceWriter::TraceWriter(const std::filesystem::path& path) : path_(path) {
  if (path.empty()) return;
  out_.open(path);
  if (!out_)
    throw std::runtime_error(cat(path.string(), ": cannot write the trace (", std::strerror(errno), ")"));
  out_ << kHeader << '\n';
}

void TraceWriter::write(const StepSample& s, double offset, int stage) {
  if (!out_.is_open()) return;
  char line[512];
  int n = std::snprintf(line, sizeof line, "%.4f,%d", s.time + offset, stage);
  auto three = [&](const std::array<double, 3>& v) {
    n += std::snprintf(line + n, sizeof line - n, ",%.6g,%.6g,%.6g", v[0], v[1], v[2]);
  };
  three(s.force);
  three(s.moment);
  three(s.output);
  three(s.target);
  three(s.position);
  three(s.external);
  n += std::snprintf(line + n, sizeof line - n, ",%.6g,%llu\n", s.cost,
                     static_cast<unsigned long long>(s.version));
  out_.write(line, n);
}

void TraceWriter::flush() {
  if (out_.is_open()) out_.flush();
}

void TraceWriter::finish() {
  if (!out_.is_open()) return;
  out_.close();  // a write error can also come at the close
  if (out_.fail())
    throw std::runtime_error(cat(path_.string(), ": the trace could not be written completely"));
}

}  // namespace robian
