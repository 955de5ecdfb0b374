#include "engine/trajectory.h"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/format.h"
#include "base/text_file.h"
#include "engine/history.h"
#include "engine/network_file.h"
#include "engine/tdbptt.h"

namespace robian {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(trim(line.substr(start, comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

}  // namespace

Trajectory parse_trajectory_csv(std::string_view text, const std::filesystem::path& source, int inputs,
                                int outputs) {
  auto fail = [&](const std::string& problem) -> void { throw FileError(source, problem); };

  std::vector<std::string_view> lines;
  for (std::size_t start = 0; start <= text.size();) {
    const std::size_t nl = text.find('\n', start);
    lines.push_back(text.substr(start, nl == std::string_view::npos ? std::string_view::npos : nl - start));
    if (nl == std::string_view::npos) break;
    start = nl + 1;
  }
  std::size_t first = 0;
  while (first < lines.size() && trim(lines[first]).empty()) ++first;
  if (first == lines.size()) fail("empty file (expected a header line)");

  // Map each expected column name to its position in the header.
  const std::vector<std::string_view> header = split(lines[first]);
  const int columns = inputs + outputs;
  std::vector<int> position(static_cast<std::size_t>(columns), -1);  // in_* then e_*
  for (std::size_t c = 0; c < header.size(); ++c) {
    const std::string_view name = header[c];
    int index = -1, slot = -1;
    auto parse_index = [&](std::string_view digits) {
      const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), index);
      // A name is written exactly: "in_1", not "in_01" (leading zeros would alias two names).
      const bool canonical = !digits.empty() && (digits.size() == 1 || digits[0] != '0');
      return canonical && ec == std::errc() && end == digits.data() + digits.size() && index >= 0;
    };
    if (name.starts_with("in_") && parse_index(name.substr(3)) && index < inputs)
      slot = index;
    else if (name.starts_with("e_") && parse_index(name.substr(2)) && index < outputs)
      slot = inputs + index;
    if (slot < 0)
      fail(cat("header column ", c + 1, " \"", name, "\" is not one of in_0..in_", inputs - 1, ", e_0..e_",
               outputs - 1, " (the network has ", inputs, " inputs and ", outputs, " outputs)"));
    if (position[slot] >= 0) fail(cat("header names column \"", name, "\" twice"));
    position[slot] = static_cast<int>(c);
  }
  for (int s = 0; s < columns; ++s)
    if (position[s] < 0)
      fail(s < inputs ? cat("header lacks column in_", s) : cat("header lacks column e_", s - inputs));

  std::vector<std::vector<double>> rows;
  for (std::size_t l = first + 1; l < lines.size(); ++l) {
    if (trim(lines[l]).empty()) continue;
    const std::vector<std::string_view> fields = split(lines[l]);
    if (static_cast<int>(fields.size()) != columns)
      fail(cat("line ", l + 1, " has ", fields.size(), " fields, the header has ", columns));
    std::vector<double> row(static_cast<std::size_t>(columns));
    for (int s = 0; s < columns; ++s) {
      const std::string_view f = fields[position[s]];
      double v = 0.0;
      const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
      if (ec != std::errc() || end != f.data() + f.size() || f.empty())
        fail(cat("line ", l + 1, ", column \"", header[position[s]], "\": \"", f, "\" is not a number"));
      if (!std::isfinite(v))
        fail(cat("line ", l + 1, ", column \"", header[position[s]], "\": value is not finite"));
      row[s] = v;
    }
    rows.push_back(std::move(row));
  }
  if (rows.empty()) fail("no data rows after the header");

  Trajectory t;
  const auto steps = static_cast<Eigen::Index>(rows.size());
  t.inputs.resize(steps, inputs);
  t.errors.resize(steps, outputs);
  for (Eigen::Index r = 0; r < steps; ++r) {
    for (int s = 0; s < inputs; ++s) t.inputs(r, s) = rows[r][s];
    for (int s = 0; s < outputs; ++s) t.errors(r, s) = rows[r][inputs + s];
  }
  return t;
}

Trajectory load_trajectory_csv(const std::filesystem::path& path, int inputs, int outputs) {
  return parse_trajectory_csv(read_text_file(path), path, inputs, outputs);
}

WindowGradient window_gradient(const NetworkSpec& spec, const Parameters& parameters,
                               const Eigen::Ref<const Eigen::VectorXd>& initial_state,
                               const Trajectory& trajectory, int window) {
  const Topology& t = spec.topology;
  if (initial_state.size() != spec.size())
    throw std::invalid_argument(
        cat("initial state has ", initial_state.size(), " entries, network has ", spec.size()));
  if (trajectory.inputs.cols() != t.inputs || trajectory.errors.cols() != t.outputs ||
      trajectory.errors.rows() != trajectory.inputs.rows())
    throw std::invalid_argument("trajectory shape does not match the network");
  if (window < 1 || window > trajectory.steps())
    throw std::invalid_argument(
        cat("window ", window, " must lie in [1, ", trajectory.steps(), "] (the trajectory's rows)"));

  LearnerSettings settings;
  settings.window = window;
  TdbpttLearner learner(spec, parameters, settings, window);
  History history(spec, window);
  PropagationState state(spec);
  state.y = initial_state;
  Eigen::VectorXd inputs(t.inputs), errors(t.outputs);
  for (int r = 0; r < trajectory.steps(); ++r) {
    // A network without inputs has an empty (null) input matrix: a row of it would offset a null
    // pointer inside Eigen (undefined behaviour), so it is not taken.
    if (t.inputs > 0) inputs = trajectory.inputs.row(r).transpose();
    errors = trajectory.errors.row(r).transpose();
    propagate(spec, parameters, inputs, state);
    history.push(state.y_prev, state.f, errors, learner.version());
  }
  if (!learner.photograph(history) || learner.backpropagate_costs() != LearnOutcome::kApplied)
    throw std::logic_error("window_gradient: the history does not cover the window");
  learner.compute_gradient();
  return {learner.loss(), learner.gradient()};
}

}  // namespace robian
