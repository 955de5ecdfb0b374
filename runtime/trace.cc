#include "runtime/trace.h"

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <stdexcept>

#include "base/enum_names.h"
#include "base/file_error.h"
#include "base/format.h"
#include "base/text_file.h"
#include "engine/tdbptt.h"

namespace robian {

CsvWriter::CsvWriter(const std::filesystem::path& path, const char* header, const char* what)
    : path_(path), what_(what) {
  if (path.empty()) return;
  out_.open(path);
  if (!out_)
    throw std::runtime_error(cat(path.string(), ": cannot write ", what, " (", std::strerror(errno), ")"));
  out_ << header << '\n';
}

void CsvWriter::write_line(const char* line, int size) {
  out_.write(line, size);
  if (!out_) note_failure();
}

void CsvWriter::flush() {
  if (!out_.is_open()) return;
  out_.flush();
  if (!out_) note_failure();
}

void CsvWriter::note_failure() {
  const int err = errno;  // the failed write's, when the stream's buffer went to the system
  if (error_.empty())
    error_ = cat(path_.string(), ": ", what_, " could not be written completely (",
                 err != 0 ? std::strerror(err) : "write error", ")");
  out_.close();
}

void CsvWriter::finish() {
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

namespace {

// Appends ",a,b,c" to a row being formatted.
void three(char* line, int& n, int capacity, const std::array<double, 3>& v) {
  n += std::snprintf(line + n, static_cast<std::size_t>(capacity - n), ",%.6g,%.6g,%.6g", v[0], v[1], v[2]);
}

}  // namespace

void TraceWriter::write(const StepSample& s, double offset, int stage) {
  if (!open()) return;
  char line[640];
  constexpr int kCap = sizeof line;
  int n = std::snprintf(line, sizeof line, "%.4f,%d", s.time + offset, stage);
  three(line, n, kCap, s.force);
  three(line, n, kCap, s.moment);
  three(line, n, kCap, s.output);
  three(line, n, kCap, s.target);
  three(line, n, kCap, s.position);
  three(line, n, kCap, s.external);
  n += std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), ",%.6g,%llu", s.cost,
                     static_cast<unsigned long long>(s.version));
  three(line, n, kCap, s.input);
  three(line, n, kCap, s.error);
  // (The file's numbers are finite: a margin of -inf, no support at all, as -1e3 m, and the CoP of
  // no foot bearing weight, which is none, as 0.)
  const auto cop = [&s](int i) { return std::isfinite(s.cop[i]) ? s.cop[i] : 0.0; };
  n += std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), ",%d,%d,%.6g,%.6g,%.6g", s.bearing,
                     s.fallen ? 1 : 0, cop(0), cop(1), std::max(-1e3, std::min(1e3, s.margin_m)));
  line[n++] = '\n';
  write_line(line, n);
}

constexpr EnumNames<LearnOutcome, 4> kOutcomes{"outcome",
                                               {{{LearnOutcome::kApplied, "applied"},
                                                 {LearnOutcome::kShortHistory, "short_history"},
                                                 {LearnOutcome::kMissingParameters, "missing_parameters"},
                                                 {LearnOutcome::kRejectedNonFinite, "rejected"}}}};

// (Its names are string literals: .data() is NUL-terminated, for printf.)
std::string_view learn_outcome_name(std::uint32_t outcome) {
  return kOutcomes.name(static_cast<LearnOutcome>(outcome));
}

void LearningWriter::write(const LearnSample& s, double offset) {
  if (!open()) return;
  char line[768];
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const int n = std::snprintf(line, sizeof line,
                              "%.4f,%llu,%s,%d,%d,%d,%.8g,%.8g,%.8g,%.8g,%llu,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%"
                              ".6g,%llu,%llu,%llu,%llu,%llu,%llu,%.6g\n",
                              s.time + offset, u(s.iteration), learn_outcome_name(s.outcome).data(),
                              (s.flags & LearnSample::kLearning) != 0, (s.flags & LearnSample::kClipped) != 0,
                              (s.flags & LearnSample::kHolding) != 0, s.loss, s.grad_norm, s.eta, s.step_norm,
                              u(s.version), s.w_hidden, s.w_output, s.bias, s.tau_min, s.tau_mean, s.tau_max,
                              s.guard_ratio, u(s.guard_reverts), u(s.guard_new_best), u(s.guard_holds),
                              u(s.trips), u(s.replay_accepted), u(s.replay_rejected), s.replay_ratio);
  write_line(line, std::min(n, static_cast<int>(sizeof line) - 1));
}

namespace {

// A header's column names.
std::vector<std::string_view> columns_of(std::string_view header) {
  std::vector<std::string_view> columns;
  for (;;) {
    const std::size_t comma = header.find(',');
    columns.push_back(header.substr(0, comma));
    if (comma == std::string_view::npos) return columns;
    header.remove_prefix(comma + 1);
  }
}

// The rows of a CSV record as cells, checked for their count, each handed to `row` with its
// columns' names; a partial record's last line ("# why") goes to `ends`. `header` says whether a
// first line is one this record takes and sets the columns. Messages name the file and the line.
class CsvRows {
 public:
  CsvRows(std::string_view text, const std::filesystem::path& source) : text_(text), source_(source) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw FileError(source_, cat("line ", line_no_, ": ", what));
  }
  // A cell as a number; nan only where allowed.
  double number(std::string_view cell, std::size_t column, bool nan_allowed = false) const {
    double v = 0.0;
    if (nan_allowed && (cell == "nan" || cell == "-nan")) return std::nan("");
    const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
    if (ec != std::errc() || ptr != cell.data() + cell.size() || !std::isfinite(v))
      fail(cat("column ", columns_[column], ": \"", cell, "\" is not a finite number"));
    return v;
  }
  double whole(std::string_view cell, std::size_t column) const {
    const double v = number(cell, column);
    if (v < 0 || v != std::floor(v)) fail(cat(columns_[column], " ", v, ": expected a whole number >= 0"));
    return v;
  }

  void read(const std::function<std::vector<std::string_view>(std::string_view)>& header,
            const std::function<void(const std::vector<std::string_view>&)>& row, std::string* ends) {
    std::size_t at = 0;
    std::vector<std::string_view> cells;
    while (at < text_.size()) {
      const std::size_t end = std::min(text_.find('\n', at), text_.size());
      std::string_view line = text_.substr(at, end - at);
      at = end + 1;
      ++line_no_;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      if (line_no_ == 1) {
        columns_ = header(line);
        continue;
      }
      if (line.rfind("# ", 0) == 0) {  // a partial record says why it ends, on its last line
        if (ends) *ends = std::string(line.substr(2));
        if (text_.find_first_not_of("\r\n", at) != std::string_view::npos)
          fail("rows after the line saying why it ends");
        break;
      }
      if (line.empty()) fail("an empty line");
      cells.clear();
      for (std::size_t from = 0;;) {
        const std::size_t comma = line.find(',', from);
        cells.push_back(line.substr(from, comma == std::string_view::npos ? comma : comma - from));
        if (comma == std::string_view::npos) break;
        from = comma + 1;
      }
      if (cells.size() != columns_.size()) fail(cat(cells.size(), " columns, expected ", columns_.size()));
      row(cells);
    }
    if (line_no_ == 0) throw FileError(source_, "empty: expected the header and rows");
  }
  std::size_t line() const { return line_no_; }

 private:
  std::string_view text_;
  const std::filesystem::path& source_;
  std::vector<std::string_view> columns_;
  std::size_t line_no_ = 0;
};

}  // namespace

Trace read_trace(const std::filesystem::path& path) { return parse_trace(read_text_file(path), path); }

Trace parse_trace(std::string_view text, const std::filesystem::path& source) {
  Trace trace;
  CsvRows csv(text, source);
  double last_time = -INFINITY;
  csv.read(
      [&](std::string_view line) {
        if (line == TraceWriter::kHeaderWithoutInputs) {
          trace.inputs = false;
          return columns_of(line);
        }
        if (line == TraceWriter::kHeaderWithoutStance) return columns_of(line);
        if (line != TraceWriter::kHeader) csv.fail(cat("expected the header \"", TraceWriter::kHeader, "\""));
        return columns_of(line);
      },
      [&](const std::vector<std::string_view>& cells) {
        std::array<double, 33> v{};
        v[28] = -1;  // an older trace: no stance
        // (Traces written before the CoP of no support was written as 0 have "nan" there.)
        for (std::size_t c = 0; c < cells.size(); ++c) v[c] = csv.number(cells[c], c, c == 30 || c == 31);
        if (v[0] < last_time) csv.fail(cat("time ", v[0], " s comes after ", last_time, " s"));
        last_time = v[0];
        if (v[1] != 0 && v[1] != 1 && v[1] != 2) csv.fail(cat("stage ", v[1], ": expected 0, 1 or 2"));
        csv.whole(cells[21], 21);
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
          s.input[a] = v[22 + a];
          s.error[a] = v[25 + a];
        }
        s.cost = v[20];
        s.version = static_cast<std::uint64_t>(v[21]);
        if (v[28] != -1 && v[28] != 0 && v[28] != 1 && v[28] != 2 && v[28] != 3)
          csv.fail(cat("bearing ", v[28], ": expected -1 (no feet) or 0 to 3"));
        if (v[29] != 0 && v[29] != 1) csv.fail(cat("fallen ", v[29], ": expected 0 or 1"));
        s.bearing = static_cast<int>(v[28]);
        s.fallen = v[29] != 0;
        if ((std::isnan(v[30]) || std::isnan(v[31])) && v[28] != 0)
          csv.fail(cat("column cop_x or cop_z: nan where a foot bears weight (bearing ", v[28], ")"));
        s.cop = {std::isnan(v[30]) ? 0.0 : v[30], std::isnan(v[31]) ? 0.0 : v[31]};
        s.margin_m = v[32];
        s.step = trace.rows.size();
        trace.rows.push_back(row);
      },
      &trace.ends);
  return trace;
}

std::vector<LearnSample> read_learning(const std::filesystem::path& path) {
  return parse_learning(read_text_file(path), path);
}

std::vector<LearnSample> parse_learning(std::string_view text, const std::filesystem::path& source) {
  std::vector<LearnSample> out;
  CsvRows csv(text, source);
  double last_time = -INFINITY;
  csv.read(
      [&](std::string_view line) {
        if (line != LearningWriter::kHeader)
          csv.fail(cat("expected the header \"", LearningWriter::kHeader, "\""));
        return columns_of(line);
      },
      [&](const std::vector<std::string_view>& cells) {
        LearnSample s;
        s.time = csv.number(cells[0], 0);
        if (s.time < last_time) csv.fail(cat("time ", s.time, " s comes after ", last_time, " s"));
        last_time = s.time;
        s.iteration = static_cast<std::uint64_t>(csv.whole(cells[1], 1));
        try {
          s.outcome = static_cast<std::uint32_t>(kOutcomes.parse(cells[2]));
        } catch (const std::invalid_argument& e) {
          csv.fail(cat("column outcome: ", e.what()));
        }
        constexpr std::array<std::uint32_t, 3> kFlags{LearnSample::kLearning, LearnSample::kClipped,
                                                      LearnSample::kHolding};
        for (std::size_t f = 0; f < kFlags.size(); ++f) {
          const double v = csv.whole(cells[3 + f], 3 + f);
          if (v > 1) csv.fail(cat(columns_of(LearningWriter::kHeader)[3 + f], " ", v, ": expected 0 or 1"));
          if (v == 1) s.flags |= kFlags[f];
        }
        double* reals[] = {&s.loss, &s.grad_norm, &s.eta, &s.step_norm};
        for (std::size_t i = 0; i < 4; ++i) *reals[i] = csv.number(cells[6 + i], 6 + i);
        s.version = static_cast<std::uint64_t>(csv.whole(cells[10], 10));
        double* norms[] = {&s.w_hidden, &s.w_output, &s.bias, &s.tau_min, &s.tau_mean, &s.tau_max};
        for (std::size_t i = 0; i < 6; ++i) *norms[i] = csv.number(cells[11 + i], 11 + i);
        s.guard_ratio = csv.number(cells[17], 17, true);
        std::uint64_t* counts[] = {&s.guard_reverts, &s.guard_new_best,  &s.guard_holds,
                                   &s.trips,         &s.replay_accepted, &s.replay_rejected};
        for (std::size_t i = 0; i < 6; ++i)
          *counts[i] = static_cast<std::uint64_t>(csv.whole(cells[18 + i], 18 + i));
        s.replay_ratio = csv.number(cells[24], 24, true);
        out.push_back(s);
      },
      nullptr);
  return out;
}

}  // namespace robian
