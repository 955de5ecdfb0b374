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
  if (!out_) note_failure();
}

void TraceWriter::flush() {
  if (!out_.is_open()) return;
  out_.flush();
  if (!out_) note_failure();
}

void TraceWriter::note_failure() {
  const int err = errno;  // the failed write's, when the stream's buffer went to the system
  if (error_.empty())
    error_ = cat(path_.string(), ": the trace could not be written completely (",
                 err != 0 ? std::strerror(err) : "write error", ")");
  out_.close();
}

void TraceWriter::finish() {
  if (out_.is_open()) {
    out_.close();  // a write error can also come at the close
    if (out_.fail()) note_failure();
  }
  if (error_.empty()) return;
  // Cut where the system refused a buffer, the file may end inside a row: keep the whole rows.
  std::error_code ec;
  if (const auto size = std::filesystem::file_size(path_, ec); !ec && size > 0) {
    std::ifstream in(path_, std::ios::binary);
    std::uintmax_t keep = size;
    char c = 0;
    while (keep > 0 && in.seekg(static_cast<std::streamoff>(keep - 1)) && in.get(c) && c != '\n') --keep;
    in.close();
    if (keep < size) std::filesystem::resize_file(path_, keep, ec);
  }
  throw std::runtime_error(error_);
}

}  // namespace robian
