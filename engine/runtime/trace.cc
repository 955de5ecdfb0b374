#include "engine/runtime/trace.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "engine/base/file_error.h"
#include "engine/base/format.h"
#include "engine/base/text_file.h"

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

Trace read_trace(const std::filesystem::path& path) { return parse_trace(read_text_file(path), path); }

Trace parse_trace(std::string_view text, const std::filesystem::path& source) {
  // The columns' names, for the messages, from the header the writer writes.
  std::vector<std::string_view> columns;
  for (std::string_view h = TraceWriter::kHeader;;) {
    const std::size_t comma = h.find(',');
    columns.push_back(h.substr(0, comma));
    if (comma == std::string_view::npos) break;
    h.remove_prefix(comma + 1);
  }
  constexpr std::size_t kWidth = 22;  // the values write() writes, in its order
  if (columns.size() != kWidth) throw std::logic_error("TraceWriter::kHeader and parse_trace disagree");
  Trace trace;
  std::size_t line_no = 0, at = 0;
  auto fail = [&](const std::string& what) { throw FileError(source, cat("line ", line_no, ": ", what)); };
  double last_time = -INFINITY;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    std::string_view line = text.substr(at, end - at);
    at = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_no == 1) {
      if (line != TraceWriter::kHeader) fail(cat("expected the header \"", TraceWriter::kHeader, "\""));
      continue;
    }
    if (line.rfind("# ", 0) == 0) {  // a partial trace says why it ends, on its last line
      trace.ends = std::string(line.substr(2));
      if (text.find_first_not_of("\r\n", at) != std::string_view::npos)
        fail("rows after the line saying why it ends");
      break;
    }
    if (line.empty()) fail("an empty line");
    double v[kWidth];
    std::size_t column = 0, from = 0;
    for (; column < kWidth; ++column) {
      const std::size_t comma = line.find(',', from);
      const std::string_view cell = line.substr(from, comma == std::string_view::npos ? comma : comma - from);
      const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v[column]);
      if (ec != std::errc() || ptr != cell.data() + cell.size() || !std::isfinite(v[column]))
        fail(cat("column ", columns[column], ": \"", cell, "\" is not a finite number"));
      if (comma == std::string_view::npos) {
        if (column + 1 != kWidth) fail(cat(column + 1, " columns, expected ", kWidth));
        break;
      }
      from = comma + 1;
      if (column + 1 == kWidth) fail(cat("more than ", kWidth, " columns"));
    }
    if (v[0] < last_time) fail(cat("time ", v[0], " s comes after ", last_time, " s"));
    last_time = v[0];
    if (v[1] != 0 && v[1] != 1 && v[1] != 2) fail(cat("stage ", v[1], ": expected 0, 1 or 2"));
    if (v[21] < 0 || v[21] != std::floor(v[21]))
      fail(cat("version ", v[21], ": expected a whole number >= 0"));
    TraceRow row;
    row.stage = static_cast<int>(v[1]);
    StepSample& s = row.sample;
    s.time = v[0];
    for (int a = 0; a < 3; ++a) {
      s.force[a] = v[2 + a];
      s.moment[a] = v[5 + a];
      s.output[a] = v[8 + a];
      s.target[a] = v[11 + a];
      s.position[a] = v[14 + a];
      s.external[a] = v[17 + a];
    }
    s.cost = v[20];
    s.version = static_cast<std::uint64_t>(v[21]);
    s.step = trace.rows.size();
    trace.rows.push_back(row);
  }
  if (line_no == 0) throw FileError(source, "empty: expected the header and rows");
  return trace;
}

}  // namespace robian
