#include "engine/runtime/balance_controller.h"

#include "engine/runtime/identification.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/base/format.h"
#include "plant/linear_loop.h"

namespace robian {
namespace {

constexpr int kStateRingCapacity = 1024;  // stored states between P and the learner

std::uint64_t bits(double v) {
  std::uint64_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

}  // namespace

namespace {

// The controller's model of the torso, with the boards' command tick at the propagation period.
TorsoConfig loop_torso(const ControllerConfig& c) {
  TorsoConfig model = c.loop_model;
  model.command_period_s = model.step_s * c.sensor_steps_per_propagation;
  return model;
}

// The axis's loop (plant/linear_loop.h) on the controller's model; `period_force` and
// `period_position` get, for each period from the one the target is held in, the period-mean
// m a and the end-of-period position.
void pulse_response(const ControllerConfig& c, int axis, int periods, std::vector<double>& period_force,
                    std::vector<double>& period_position) {
  LinearAxisLoop loop(loop_torso(c), axis);
  const int steps = c.sensor_steps_per_propagation;
  period_force.assign(static_cast<std::size_t>(periods), 0.0);
  period_position.assign(static_cast<std::size_t>(periods), 0.0);
  for (int period = 0; period < periods; ++period) {
    double sum = 0.0;
    for (int i = 0; i < steps; ++i) sum += loop.step(period == 0 ? 1.0 : 0.0);
    period_force[period] = sum / steps;
    period_position[period] = loop.position();
  }
}

// The axis's loop as the push estimate models it: with the motor's limits and the stops, to stay
// with the plant when it saturates.
// The learner, in the closed-loop mode with its model when the config asks for it.
TdbpttLearner make_learner(const ControllerConfig& c, const Parameters& initial) {
  validate_parameters(c.spec, initial);
  TdbpttLearner learner(c.spec, initial, c.learner, c.max_window);
  if (c.error_mode == ErrorMode::kClosedLoop) learner.set_loop_model(closed_loop_model(c));
  return learner;
}

LinearAxisLoop model_axis(const ControllerConfig& c, int axis) {
  return LinearAxisLoop(loop_torso(c), axis, true);
}

}  // namespace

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

std::string_view to_string(ErrorMode mode) {
  switch (mode) {
    case ErrorMode::kPaper:
      return "paper";
    case ErrorMode::kSensitivity:
      return "sensitivity";
    case ErrorMode::kClosedLoop:
      return "closed_loop";
  }
  return "?";
}

std::string_view to_string(ForceInput input) {
  return input == ForceInput::kMeasured ? "measured" : "push_estimate";
}

ForceInput parse_force_input(std::string_view name) {
  if (name == "measured") return ForceInput::kMeasured;
  if (name == "push_estimate") return ForceInput::kPushEstimate;
  throw std::invalid_argument(cat("unknown force input \"", name, "\" (expected measured or push_estimate)"));
}

ErrorMode parse_error_mode(std::string_view name) {
  if (name == "paper") return ErrorMode::kPaper;
  if (name == "sensitivity") return ErrorMode::kSensitivity;
  if (name == "closed_loop") return ErrorMode::kClosedLoop;
  throw std::invalid_argument(
      cat("unknown error mode \"", name, "\" (expected paper, sensitivity or closed_loop)"));
}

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
    if (!(loop_model.mass[a] > 0) || !(loop_model.actuator[a].bandwidth_hz > 0) ||
        !(loop_model.actuator[a].damping > 0))
      throw std::invalid_argument(cat("loop model, axis ", a, ": mass ", loop_model.mass[a],
                                      " kg, bandwidth ", loop_model.actuator[a].bandwidth_hz, " Hz, damping ",
                                      loop_model.actuator[a].damping, ": all must be > 0"));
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
  if (!(average_updates >= 0) || !std::isfinite(average_updates))
    throw std::invalid_argument(cat("average_updates: ", average_updates, ": must be >= 0 (0: no average)"));
  if (!(position_cost >= 0) || !std::isfinite(position_cost))
    throw std::invalid_argument(cat("position_cost: ", position_cost, ": must be >= 0"));
  if (!(loop_model.step_s > 0))
    throw std::invalid_argument(cat("loop model: step_s ", loop_model.step_s, ": must be > 0"));
  if (!(loop_model.command_delay_s >= 0) ||
      !(loop_model.command_delay_s <= TorsoConfig::kMaxCommandDelaySteps * loop_model.step_s * (1 + 1e-9)))
    throw std::invalid_argument(cat("loop model: command delay ", loop_model.command_delay_s,
                                    " s: must be in [0, ", TorsoConfig::kMaxCommandDelaySteps,
                                    " physics steps]"));
  if (replay) {
    replay->validate();
    if (error_mode != ErrorMode::kClosedLoop || force_input != ForceInput::kPushEstimate)
      throw std::invalid_argument(
          "learning.replay: needs error.mode closed_loop and network.force_input push_estimate (replay "
          "imagines the loop through the closed-loop mode's model, with the push estimate as the pushes)");
  }
  if (sensor_steps_per_propagation < 1)
    throw std::invalid_argument(
        cat("sensor_steps_per_propagation: ", sensor_steps_per_propagation, ": must be >= 1"));
}

BalanceController::BalanceController(const ControllerConfig& config, const Parameters& initial)
    : config_((config.validate(), config)),
      n_(config.spec.size()),
      d_(config.spec.topology.driven()),
      o_(config.spec.topology.outputs),
      state_(config.spec),
      inputs_(Eigen::VectorXd::Zero(config.spec.topology.inputs)),
      model_{model_axis(config, 0), model_axis(config, 1), model_axis(config, 2)},
      parameters_(Published{initial, initial, 0}),
      observed_(Published{initial, initial, 0}),
      states_(kStateRingCapacity,
              11 + config.spec.size() + config.spec.topology.driven() + config.spec.topology.outputs),
      samples_(1 << 14),
      learn_samples_(1 << 12),
      settings_mailbox_(config.learner),
      settings_requested_(config.learner),
      replace_mailbox_(initial),
      learner_(make_learner(config, initial)),
      history_(config.spec,
               config.max_window + 8 + (learner_.closed_loop() ? learner_.loop_model().lags : 0)) {
  effective_window_.store(config_.learner.window);
  effective_eta_.store(config_.learner.eta);
  current_eta_.store(config_.learner.eta);
  parameters_.update();  // P's front: the initial set
  current_ = &parameters_.front();
  for (int i = 0; i < kDelaySlots; ++i) {
    pending_y_prev_[i] = Eigen::VectorXd::Zero(n_);
    pending_f_[i] = Eigen::VectorXd::Zero(d_);
  }
  record_.assign(states_.words(), 0);
  guard_best_ = initial;
  average_ = initial;
  before_ = initial;
  guard_window_steps_ =
      config_.guard_window_s > 0
          ? std::max(1, static_cast<int>(std::lround(config_.guard_window_s / config_.spec.dt)))
          : 0;
  trip_window_steps_ =
      config_.trip_window_s > 0
          ? std::max(1, static_cast<int>(std::lround(config_.trip_window_s / config_.spec.dt)))
          : 0;
  for (auto& slot : step_encoder_none_) slot.fill(std::numeric_limits<double>::infinity());
  if (config_.replay && config_.error_mode == ErrorMode::kClosedLoop) {
    replay_ = std::make_unique<ReplayLearner>(config_.spec, replay_model(config_), *config_.replay,
                                              config_.learner, initial);
    replay_out_ = initial;
  }
  read_buffer_.assign(states_.words(), 0);
  record_values_.assign(static_cast<std::size_t>(n_ + d_ + o_), 0.0);

  if (config_.error_mode == ErrorMode::kSensitivity) {
    sensitivity_ = loop_sensitivity(config_);
    lookahead_ = static_cast<int>(sensitivity_.size()) - 1;
  } else {
    sensitivity_ = {1.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    lookahead_ = 0;
  }
}

void BalanceController::measure(const Measurement& m) {
  if (m.status & kStatusLinkLost) {  // stale: not a measurement of this period
    link_lost_ = true;
    return;
  }
  if (m.status & kStatusBoardHeld) {  // the board's targets, not ours: no consequence of P's
    board_held_ = true;
    return;
  }
  for (int a = 0; a < 3; ++a) {
    wrench_sum_[a] += m.wrench.force[a];
    wrench_sum_[3 + a] += m.wrench.moment[a];
  }
  // The model takes the physics steps the plant took since the last measurement, with the target
  // it had; by the measurement's time, so that the first one (the plant at rest, before any step)
  // and a lost one keep the model in phase with the boards' command ticks. The target is the one
  // the plant says its boards applied where it knows it (a missed tick then is no push), else the
  // one sent. It always runs: the guard's estimate of the no-control cost needs it too.
  {
    const std::array<double, 3>& target = m.applied_known ? m.applied : last_command_.target;
    const double h = config_.loop_model.step_s;
    // A long gap (or a controller that starts on a plant already running, a board that has run
    // since its start): resume at the plant's time, the boards' command tick in phase with its.
    if (std::abs(m.time - model_time_) > 100 * h) {  // (backwards too: a board that restarted)
      model_time_ = m.time - h;
      for (auto& axis : model_) axis.set_phase(std::llround(model_time_ / h));
    }
    // A missed tick (status bit 4) fell in the steps since the last measurement: the models'
    // next tick, among these steps, is missed too.
    bool missed = m.status & kStatusTickMissed;
    while (model_time_ + 0.5 * h < m.time) {
      for (int a = 0; a < 3; ++a) {
        if (missed) model_[a].miss_next_tick();
        model_sum_[a] += model_[a].step(target[a]);
      }
      missed = false;
      model_time_ += h;
    }
  }
  encoder_ = m.encoder;
  if (encoder_known_ && m.time > encoder_time_) {  // (a repeated measurement moves nothing)
    for (int a = 0; a < 3; ++a) velocity_[a] = (m.encoder[a] - last_encoder_[a]) / (m.time - encoder_time_);
    velocity_time_ = m.time;
    velocity_known_ = true;
  }
  if (!encoder_known_ || m.time > encoder_time_) last_encoder_ = m.encoder, encoder_time_ = m.time;
  encoder_known_ = true;
  ++measured_;
}

// The encoders' estimate of this period's push, eq. 18 with the trunk locked: along each axis
// the sensor force is its mass's m a less the push, and the period's mean acceleration is the
// change of the mass's velocity over the period (from the encoders, sample to sample) over its
// length. It needs the masses only: no model of the loop, its boards or a link's delay. The
// encoders' quantisation makes it noisier than the model's, never biased by the network's own
// force. The trip judges by it, and the guard checks the model's estimate against it.
void BalanceController::encoder_estimate(const std::array<double, 3>& force, double scale) {
  const int slot = static_cast<int>(step_ % kDelaySlots);
  const bool known = velocity_known_ && period_start_known_ && velocity_time_ > period_start_time_;
  if (known) {
    const double span = velocity_time_ - period_start_time_;
    for (int a = 0; a < 3; ++a) {
      const double acceleration = (velocity_[a] - period_start_velocity_[a]) / span;
      const double push = (force[a] - config_.loop_model.mass[a] * acceleration) * scale;
      step_encoder_none_[slot][a] = push * push;
    }
  } else {
    step_encoder_none_[slot].fill(std::numeric_limits<double>::infinity());  // unknown: the model's
  }
  period_start_velocity_ = velocity_, period_start_time_ = velocity_time_;
  period_start_known_ = velocity_known_;
  if (trip_window_steps_ == 0 || !known) return;
  for (int a = 0; a < 3; ++a) {
    trip_cost_[a] += step_cost_[slot][a];
    trip_none_[a] += step_encoder_none_[slot][a];
  }
  if (++trip_steps_ < trip_window_steps_) return;
  // One sum over the axes: a network still learning may answer a push on one axis with its
  // masses on another, which the guard's revert is for; an unstable loop puts out far more than
  // any push of this window and the one before it could explain (its answer may outlast a push).
  const double floor = 0.25 * scale * scale * trip_steps_;  // a 0.5 N RMS floor
  double cost = 0.0, none = 0.0;
  for (int a = 0; a < 3; ++a) cost += trip_cost_[a], none += trip_none_[a] + trip_none_before_[a];
  const double ratio = cost / std::max(none, floor);
  trip_none_before_ = trip_none_;
  counters_.trip_windows.fetch_add(1, std::memory_order_relaxed);
  counters_.trip_last_ratio.store(ratio, std::memory_order_relaxed);
  if (ratio > counters_.trip_max_ratio.load(std::memory_order_relaxed))
    counters_.trip_max_ratio.store(ratio, std::memory_order_relaxed);
  if (ratio > config_.trip_above && !guard_hold_.load(std::memory_order_relaxed)) {
    guard_hold_.store(true, std::memory_order_relaxed);
    counters_.trips.fetch_add(1, std::memory_order_relaxed);
  }
  trip_cost_ = trip_none_ = {};
  trip_steps_ = 0;
}

Command BalanceController::propagate(double now, const std::array<double, 3>& external) {
  counters_.propagations.fetch_add(1, std::memory_order_relaxed);  // every P, a held one too
  if (parameters_.update()) current_ = &parameters_.front();
  if (link_lost_ || board_held_) {
    // Over a lost link, or a board that holds its masses (HOLD or stopped, until it is armed
    // again): hold the last command, and skip the step, so that the learner sees a gap in the
    // stored states and learns from none of this (its window restarts after).
    (link_lost_ ? counters_.link_lost_steps : counters_.board_held_steps)
        .fetch_add(1, std::memory_order_relaxed);
    link_lost_ = board_held_ = false;
    wrench_sum_ = {};
    model_sum_ = {};
    encoder_known_ = velocity_known_ = period_start_known_ = false;
    measured_ = 0;
    ++step_;
    first_valid_step_ = step_;
    return last_command_;
  }
  const Published& p = *current_;

  // The period's mean wrench (the Measure task ran sensor_steps_per_propagation times).
  StepSample sample;
  sample.time = now;
  sample.step = step_;
  const double k = measured_ > 0 ? 1.0 / measured_ : 0.0;
  for (int a = 0; a < 3; ++a) {
    sample.force[a] = wrench_sum_[a] * k;
    sample.moment[a] = wrench_sum_[3 + a] * k;
  }
  sample.force[1] -= config_.weight_N;
  wrench_sum_ = {};
  const double scale = 1.0 / config_.force_scale_N;
  measured_ = 0;
  for (int a = 0; a < 3; ++a) {
    const double f = sample.force[a] * scale;
    sample.cost += f * f;
  }

  // The forces of this period are the first consequence of the output of step_ - 1; with the
  // sensitivity mode, the output of step_ - 1 - lookahead_ has now seen all it needs.
  force_[step_ % kDelaySlots] = sample.force;
  if (step_ >= first_valid_step_ + 1 + static_cast<std::uint64_t>(lookahead_)) {
    record_state(step_ - 1 - lookahead_);
    sample.error = stored_error_;
  }

  // eq. 5-8: inputs are the period-mean forces and the encoders, scaled to about [-1, 1].
  const int cslot = static_cast<int>(step_ % kDelaySlots);
  for (int a = 0; a < 3; ++a) {
    const double push = (sample.force[a] - model_sum_[a] * k) * scale;  // -P / scale, by the model
    const double measured = sample.force[a] * scale;
    step_cost_[cslot][a] = measured * measured;
    step_none_cost_[cslot][a] = push * push;
    inputs_[a] = config_.force_input == ForceInput::kPushEstimate ? push : sample.force[a] * scale;
    inputs_[3 + a] = encoder_[a] / config_.stroke_m[a];
    sample.input[a] = inputs_[a];
  }
  model_sum_ = {};
  encoder_estimate(sample.force, scale);

  robian::propagate(config_.spec, p.parameters, inputs_, state_);
  const int slot = static_cast<int>(step_ % kDelaySlots);
  pending_y_prev_[slot] = state_.y_prev;
  pending_f_[slot] = state_.f;
  pending_version_[slot] = p.version;

  Command command;
  bool finite = true;
  for (int a = 0; a < 3; ++a) {
    const double y = state_.y[n_ - o_ + a];
    finite = finite && std::isfinite(y);
    sample.output[a] = y;
    command.target[a] = std::clamp(y, -1.0, 1.0) * config_.stroke_m[a];
  }
  if (!finite) {
    command = last_command_;
    counters_.non_finite_outputs.fetch_add(1, std::memory_order_relaxed);
  }
  if (guard_hold_.load(std::memory_order_relaxed)) {  // the guard found nothing better than none
    command = Command{};
    counters_.guard_held_steps.fetch_add(1, std::memory_order_relaxed);
  }
  if (const double amplitude = excitation_.load(std::memory_order_relaxed); amplitude > 0) {
    const std::array<double, 3> e = excitation(step_, step_ < excitation_until_ ? amplitude : 0.0);
    for (int a = 0; a < 3; ++a) command.target[a] = e[a] * config_.stroke_m[a];
  }
  last_command_ = command;
  sample.target = command.target;
  sample.position = encoder_;
  sample.external = external;
  sample.version = p.version;
  samples_.write(sample);
  last_step_time_.store(now, std::memory_order_relaxed);
  ++step_;
  return command;
}

// The stored state of `step` with its error: e_j = gain_j sum_l s_l F_j(step + 1 + l), in N as in eq. 4
// (the paper's mode: s = 1, 0, 0, ...).
void BalanceController::record_state(std::uint64_t step) {
  const int slot = static_cast<int>(step % kDelaySlots);
  std::uint64_t* r = record_.data();
  r[0] = step;
  r[1] = pending_version_[slot];
  for (int i = 0; i < n_; ++i) r[2 + i] = bits(pending_y_prev_[slot][i]);
  for (int i = 0; i < d_; ++i) r[2 + n_ + i] = bits(pending_f_[slot][i]);
  for (int j = 0; j < o_; ++j) {
    double e = 0.0;
    if (config_.error_mode == ErrorMode::kClosedLoop) {
      // The cost signal of the step (engine/loop_model.h): its own period-mean force, scaled as the inputs.
      e = force_[step % kDelaySlots][j] / config_.force_scale_N;
    } else {
      for (int l = 0; l <= lookahead_; ++l) e += sensitivity_[l] * force_[(step + 1 + l) % kDelaySlots][j];
      e *= config_.error_gain[j];
    }
    r[2 + n_ + d_ + j] = bits(e);
    stored_error_[j] = e;
  }
  for (int a = 0; a < 3; ++a) {
    r[2 + n_ + d_ + o_ + a] = bits(step_cost_[step % kDelaySlots][a]);
    r[5 + n_ + d_ + o_ + a] = bits(step_none_cost_[step % kDelaySlots][a]);
    r[8 + n_ + d_ + o_ + a] = bits(step_encoder_none_[step % kDelaySlots][a]);
  }
  states_.write(r);
}

void BalanceController::take_stored_states() {
  std::uint64_t* r = read_buffer_.data();
  for (;;) {
    const auto got = states_.read(next_state_, r);
    if (got == BroadcastRing::Read::kNotYet) return;
    if (got == BroadcastRing::Read::kLost) {
      // The learner fell a whole ring behind: resume at the recent records, with a gap.
      const std::uint64_t w = states_.written(), keep = states_.capacity() / 2;
      next_state_ = std::max(next_state_ + 1, w > keep ? w - keep : 0);
      history_.clear();
      if (replay_) replay_->store().restart();
      counters_.history_gaps.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    ++next_state_;
    const std::uint64_t step = r[0];
    if (history_.size() > 0 && step != last_seq_ + 1) {
      history_.clear();
      if (replay_) replay_->store().restart();
      counters_.history_gaps.fetch_add(1, std::memory_order_relaxed);
    }
    last_seq_ = step;
    // The record's words hold doubles' bits: copied out, not read through a double pointer (which
    // strict aliasing forbids).
    std::memcpy(record_values_.data(), r + 2, sizeof(double) * record_values_.size());
    const double* values = record_values_.data();
    const Eigen::Map<const Eigen::VectorXd> y_prev(values, n_);
    const Eigen::Map<const Eigen::VectorXd> f(values + n_, d_);
    const Eigen::Map<const Eigen::VectorXd> e(values + n_ + d_, o_);
    history_.push(y_prev, f, e, r[1]);
    if (replay_) replay_->store().observe({y_prev[0], y_prev[1], y_prev[2]});  // the push estimate
    std::array<double, 9> costs;
    std::memcpy(costs.data(), r + 2 + n_ + d_ + o_, sizeof(double) * costs.size());
    if (guard_window_steps_ > 0) guard(costs);
  }
}

void BalanceController::guard(const std::array<double, 9>& costs) {
  for (int a = 0; a < 3; ++a) {
    guard_cost_[a] += costs[a];
    guard_none_[a] += costs[3 + a];
    guard_encoder_none_[a] += costs[6 + a];
  }
  if (++guard_steps_ < guard_window_steps_) return;
  if (guard_hold_.load(std::memory_order_relaxed)) {  // holding: nothing of the network to judge
    guard_cost_ = guard_none_ = guard_encoder_none_ = {};
    guard_steps_ = 0;
    return;
  }
  // A model that is wrong where the network acts (a link's delay it does not know) counts the
  // network's own force as pushes: the encoders' estimate, which needs no model, bounds it.
  for (int a = 0; a < 3; ++a) guard_none_[a] = std::min(guard_none_[a], guard_encoder_none_[a]);
  // Each axis is judged only when its stretch had pushes to speak of: an estimated no-control
  // RMS force above 0.5 N. The window's ratio is its worst judged axis's.
  const double floor = 0.25 / (config_.force_scale_N * config_.force_scale_N) * guard_steps_;
  double ratio = -1.0;
  for (int a = 0; a < 3; ++a)
    if (guard_none_[a] > floor) ratio = std::max(ratio, guard_cost_[a] / guard_none_[a]);
  if (ratio >= 0.0) {
    counters_.guard_windows.fetch_add(1, std::memory_order_relaxed);
    counters_.guard_last_ratio.store(ratio, std::memory_order_relaxed);
    if (ratio > config_.guard_revert_above) {
      guard_revert_pending_ = true;
    } else if (ratio < guard_best_ratio_) {
      guard_best_ratio_ = ratio;
      guard_best_ = learner_.parameters();
      counters_.guard_new_best.fetch_add(1, std::memory_order_relaxed);
    }
  }
  guard_cost_ = guard_none_ = guard_encoder_none_ = {};
  guard_steps_ = 0;
}

bool BalanceController::apply_guard() {
  if (!guard_revert_pending_) return false;
  guard_revert_pending_ = false;
  if (!(guard_best_ratio_ <= config_.guard_revert_above)) {
    // No set has been better than the limit, the initial one included: hold the masses at
    // neutral (the no-control level) and stop learning, until a reset or a load.
    guard_hold_.store(true, std::memory_order_relaxed);
    counters_.guard_holds.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  learner_.reset_parameters(guard_best_);
  history_.clear();
  averaged_ = 0;  // the sets that made the bad stretch leave the average
  counters_.guard_reverts.fetch_add(1, std::memory_order_relaxed);
  return true;
}

void BalanceController::publish_learn_sample(LearnOutcome outcome, const LearnReport& report, double eta) {
  const Parameters& p = learner_.parameters();
  const Topology& top = config_.spec.topology;
  LearnSample s;
  s.time = last_step_time_.load(std::memory_order_relaxed);
  s.iteration = counters_.learning_iterations.load(std::memory_order_relaxed);
  s.outcome = static_cast<std::uint32_t>(outcome);
  s.flags = (learning() ? LearnSample::kLearning : 0u) | (report.clipped ? LearnSample::kClipped : 0u) |
            (guard_holding() ? LearnSample::kHolding : 0u);
  s.loss = report.loss;
  s.grad_norm = report.grad_norm;
  s.eta = eta;
  s.step_norm = (p.flat() - before_.flat()).norm();
  s.version = learner_.version();
  s.w_hidden = p.weights().middleCols(top.inputs, top.hidden).norm();
  s.w_output = p.weights().rightCols(top.outputs).norm();
  s.bias = p.bias().tail(d_).norm();
  s.tau_min = p.tau().tail(d_).minCoeff();
  s.tau_mean = p.tau().tail(d_).mean();
  s.tau_max = p.tau().tail(d_).maxCoeff();
  const ControllerCounters& k = counters_;
  s.guard_ratio = k.guard_last_ratio.load(std::memory_order_relaxed);
  s.guard_reverts = k.guard_reverts.load(std::memory_order_relaxed);
  s.guard_new_best = k.guard_new_best.load(std::memory_order_relaxed);
  s.guard_holds = k.guard_holds.load(std::memory_order_relaxed);
  s.trips = k.trips.load(std::memory_order_relaxed);
  s.replay_accepted = k.replay_accepted.load(std::memory_order_relaxed);
  s.replay_rejected = k.replay_rejected.load(std::memory_order_relaxed);
  s.replay_ratio = k.replay_batch_ratio.load(std::memory_order_relaxed);
  learn_samples_.write(s);
}

void BalanceController::publish_learner_parameters() {
  Published& next = parameters_.back();
  next.parameters = learner_.parameters();
  next.version = learner_.version();
  if (config_.average_updates > 0) {
    ++averaged_;
    const double alpha = std::max(1.0 / config_.average_updates, 1.0 / static_cast<double>(averaged_));
    average_.flat() += alpha * (next.parameters.flat() - average_.flat());
    next.average = average_;
  } else {
    next.average = next.parameters;
  }
  parameters_.publish();
  observed_.back() = next;
  observed_.publish();
  published_version_.store(next.version, std::memory_order_release);
}

void BalanceController::set_learner_settings(const LearnerSettings& s) {
  s.validate(config_.spec, config_.max_window);  // throws, nothing changed
  std::lock_guard lock(command_mutex_);
  settings_requested_ = s;
  settings_mailbox_.publish(s);
}

LearnerSettings BalanceController::learner_settings() const {
  std::lock_guard lock(command_mutex_);
  return settings_requested_;
}

void BalanceController::replace_parameters(const Parameters& p) {
  validate_parameters(config_.spec, p);
  std::lock_guard lock(command_mutex_);
  replace_mailbox_.publish(p);
  replace_pending_.store(true, std::memory_order_release);
}

Parameters BalanceController::parameters() const {
  std::lock_guard lock(command_mutex_);
  observed_.update();
  return observed_.front().parameters;
}

Parameters BalanceController::frozen_parameters() const {
  std::lock_guard lock(command_mutex_);
  observed_.update();
  return observed_.front().average;
}

}  // namespace robian
