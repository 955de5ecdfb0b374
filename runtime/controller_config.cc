#include "runtime/controller_config.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "base/enum_names.h"
#include "base/format.h"
#include "runtime/controller_parts.h"

namespace robian {

namespace {

// The controller's model of the torso, with the boards' command tick at the propagation period.
TorsoConfig loop_torso(const ControllerConfig& c) {
  TorsoConfig model = c.model_torso;
  model.command_period_s = model.step_s * c.sensor_steps_per_propagation();
  return model;
}

// The axis's loop (plant/linear_loop.h) on the controller's model; `period_force` and
// `period_position` get, for each period from the one the target is held in, the period-mean
// m a and the end-of-period position.
void pulse_response(const ControllerConfig& c, int axis, int periods, std::vector<double>& period_force,
                    std::vector<double>& period_position) {
  LinearAxisLoop loop(loop_torso(c), axis);
  const int steps = c.sensor_steps_per_propagation();
  period_force.assign(static_cast<std::size_t>(periods), 0.0);
  period_position.assign(static_cast<std::size_t>(periods), 0.0);
  for (int period = 0; period < periods; ++period) {
    double sum = 0.0;
    for (int i = 0; i < steps; ++i) sum += loop.step(period == 0 ? 1.0 : 0.0);
    period_force[period] = sum / steps;
    period_position[period] = loop.position();
  }
}

}  // namespace

LinearAxisLoop push_estimate_loop(const ControllerConfig& c, int axis) {
  return LinearAxisLoop(loop_torso(c), axis, true);
}

// The response of the period-mean force to a unit target held for one propagation period, in
// the following periods, through the boards' linearised loop, scaled so that s_0 = 1 (the
// paper's signal is s = 1, 0, 0, ...). The full response sums to zero: a target change moves
// impulse between periods, never adds it.
std::array<double, 6> loop_sensitivity(const ControllerConfig& c) {
  std::vector<double> force, position;
  pulse_response(c, 0, 6, force, position);
  std::array<double, 6> s{};
  for (int period = 0; period < 6; ++period) s[period] = force[period] / force[0];
  return s;
}

LoopModel closed_loop_model(const ControllerConfig& c) {
  constexpr double kLongest_s = 2.0;
  const int periods = std::max(1, static_cast<int>(std::lround(kLongest_s / c.spec.dt)));
  std::array<std::vector<double>, 3> force, position;
  int lags = 1;
  for (int a = 0; a < 3; ++a) {
    pulse_response(c, a, periods, force[a], position[a]);
    // Keep the response until it has died out: every later entry below 1e-6 of its peak.
    double peak_f = 0.0, peak_x = 0.0;
    for (int l = 0; l < periods; ++l) {
      peak_f = std::max(peak_f, std::abs(force[a][l]));
      peak_x = std::max(peak_x, std::abs(position[a][l]));
    }
    for (int l = periods - 1; l >= 0; --l)
      if (std::abs(force[a][l]) > 1e-6 * peak_f || std::abs(position[a][l]) > 1e-6 * peak_x) {
        lags = std::max(lags, l + 1);
        break;
      }
  }
  const Topology& t = c.spec.topology;
  LoopModel m;
  m.lags = lags;
  m.response = Eigen::MatrixXd::Zero(t.inputs, t.outputs * lags);
  m.signal_response = Eigen::MatrixXd::Zero(t.outputs, t.outputs * lags);
  for (int a = 0; a < 3; ++a)
    for (int l = 0; l < lags; ++l) {
      // output -> target y * stroke -> force / force_scale (the cost signal, and the input when
      // it is the measured force; a push estimate does not move) and position / stroke.
      const double f = c.stroke_m[a] * force[a][l] / c.force_scale_N;
      m.signal_response(a, a * lags + l) = f;
      if (c.force_input == ForceInput::kMeasured) m.response(a, a * lags + l) = f;
      m.response(3 + a, a * lags + l) = position[a][l];
    }
  m.input_cost = Eigen::VectorXd::Zero(t.inputs);
  m.input_cost.tail(3).setConstant(c.position_cost);
  m.signal_cost = Eigen::VectorXd::Ones(t.outputs);
  return m;
}

LoopModel replay_model(const ControllerConfig& c) {
  LoopModel m = closed_loop_model(c);
  if (c.replay && c.replay->limit_cost > 0) {
    const int k = c.spec.topology.inputs;
    m.input_limit = Eigen::VectorXd::Constant(k, std::numeric_limits<double>::infinity());
    m.input_limit.tail(3).setConstant(c.replay->limit_fraction);  // the encoders, / stroke
    m.limit_cost = c.replay->limit_cost;
  }
  return m;
}

constexpr EnumNames<ErrorMode, 3> kErrorModes{"error mode",
                                              {{{ErrorMode::kPaper, "paper"},
                                                {ErrorMode::kSensitivity, "sensitivity"},
                                                {ErrorMode::kClosedLoop, "closed_loop"}}}};
constexpr EnumNames<ForceInput, 2> kForceInputs{
    "force input", {{{ForceInput::kMeasured, "measured"}, {ForceInput::kPushEstimate, "push_estimate"}}}};
std::string_view to_string(ErrorMode mode) { return kErrorModes.name(mode); }
ErrorMode parse_error_mode(std::string_view name) { return kErrorModes.parse(name); }
std::string_view to_string(ForceInput input) { return kForceInputs.name(input); }
ForceInput parse_force_input(std::string_view name) { return kForceInputs.parse(name); }

void ControllerConfig::validate() const {
  spec.validate();
  if (spec.topology.inputs != 6 || spec.topology.outputs != 3)
    throw std::invalid_argument(cat("network: the balance controller needs 6 inputs and 3 outputs, not ",
                                    spec.topology.inputs, " and ", spec.topology.outputs));
  if (max_window < 1 || max_window > 10000)
    throw std::invalid_argument(cat("max_window: ", max_window, ": must be in [1, 10000]"));
  learner.validate(spec, max_window);
  if (!(force_scale_N > 0) || !std::isfinite(force_scale_N))
    throw std::invalid_argument(cat("force_scale_N: ", force_scale_N, ": must be > 0"));
  if (!std::isfinite(weight_N)) throw std::invalid_argument("weight_N: must be finite");
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(error_gain[a]))
      throw std::invalid_argument(cat("error_gain[", a, "]: must be finite"));
    if (!(stroke_m[a] > 0))
      throw std::invalid_argument(cat("stroke_m[", a, "]: ", stroke_m[a], ": must be > 0"));
  }
  for (int a = 0; a < 3; ++a)
    if (!(model_torso.mass[a] > 0) || !(model_torso.actuator[a].bandwidth_hz > 0) ||
        !(model_torso.actuator[a].damping > 0))
      throw std::invalid_argument(cat("loop model, axis ", a, ": mass ", model_torso.mass[a],
                                      " kg, bandwidth ", model_torso.actuator[a].bandwidth_hz,
                                      " Hz, damping ", model_torso.actuator[a].damping, ": all must be > 0"));
  if (!(guard_window_s >= 0) || !std::isfinite(guard_window_s) || guard_window_s > 1e6)
    throw std::invalid_argument(
        cat("guard window: ", guard_window_s, " s: must be in [0, 1e6] (0: no guard)"));
  if (!(guard_revert_above > 0) || !std::isfinite(guard_revert_above))
    throw std::invalid_argument(cat("guard revert_above: ", guard_revert_above, ": must be > 0"));
  if (!(trip_window_s >= 0) || !std::isfinite(trip_window_s) || trip_window_s > 1e6)
    throw std::invalid_argument(
        cat("guard trip_window_s: ", trip_window_s, " s: must be in [0, 1e6] (0: no trip)"));
  if (!(trip_above > 0) || !std::isfinite(trip_above))
    throw std::invalid_argument(cat("guard trip_above: ", trip_above, ": must be > 0"));
  if (!(trip_floor_N > 0) || !std::isfinite(trip_floor_N))
    throw std::invalid_argument(cat("guard trip_floor_N: ", trip_floor_N, ": must be > 0"));
  if (!(oscillation_s >= 0) || !std::isfinite(oscillation_s) || oscillation_s > 1e6)
    throw std::invalid_argument(
        cat("guard oscillation_s: ", oscillation_s, " s: must be in [0, 1e6] (0: no oscillation watch)"));
  if (oscillation_s > 0 && oscillation_s < OscillationWatch::kSlice_s)
    throw std::invalid_argument(cat("guard oscillation_s: ", oscillation_s, " s: at least one slice of ",
                                    OscillationWatch::kSlice_s, " s (0: no oscillation watch)"));
  if (!(retry_s >= 0) || !std::isfinite(retry_s) || retry_s > 1e6)
    throw std::invalid_argument(cat("guard retry_s: ", retry_s, " s: must be in [0, 1e6] (0: no retry)"));
  if (retry_s > 0 && !replay)
    throw std::invalid_argument(cat("guard retry_s: ", retry_s,
                                    " s: needs replay (the held robot's pushes are what it learns from)"));
  if (!(oscillation_N > 0) || !std::isfinite(oscillation_N))
    throw std::invalid_argument(cat("guard oscillation_N: ", oscillation_N, ": must be > 0"));
  if (!(average_updates >= 0) || !std::isfinite(average_updates))
    throw std::invalid_argument(cat("average_updates: ", average_updates, ": must be >= 0 (0: no average)"));
  if (!(position_cost >= 0) || !std::isfinite(position_cost))
    throw std::invalid_argument(cat("position_cost: ", position_cost, ": must be >= 0"));
  if (!(model_torso.step_s > 0))
    throw std::invalid_argument(cat("loop model: step_s ", model_torso.step_s, ": must be > 0"));
  if (!(model_torso.command_delay_s >= 0) ||
      !(model_torso.command_delay_s <= TorsoConfig::kMaxCommandDelaySteps * model_torso.step_s * (1 + 1e-9)))
    throw std::invalid_argument(cat("loop model: command delay ", model_torso.command_delay_s,
                                    " s: must be in [0, ", TorsoConfig::kMaxCommandDelaySteps,
                                    " physics steps]"));
  if (replay) {
    replay->validate();
    if (error_mode != ErrorMode::kClosedLoop || force_input != ForceInput::kPushEstimate)
      throw std::invalid_argument(
          "learning.replay: needs error.mode closed_loop and network.force_input push_estimate (replay "
          "imagines the loop through the closed-loop mode's model, with the push estimate as the pushes)");
  }
  const int steps = model_torso.step_s > 0 ? sensor_steps_per_propagation() : 0;
  if (steps < 1 || std::abs(spec.dt - steps * model_torso.step_s) > 1e-9 * spec.dt)
    throw std::invalid_argument(cat("propagation period ", spec.dt,
                                    " s: must be a whole number (>= 1) of the model's ", model_torso.step_s,
                                    " s physics step"));
}

}  // namespace robian
