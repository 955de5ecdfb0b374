#include "engine/runtime/balance_controller.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "engine/format.h"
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

// The response of the period-mean force to a unit target held for one propagation period, in
// the following periods, through the boards' linearised loop (plant/linear_loop.h: command
// path, PD, the mass integrated as the plant integrates it), scaled so that s_0 = 1 (the
// paper's signal is s = 1, 0, 0, ...). The masses cancel: each axis has the same loop. The
// full response sums to zero: a target change moves impulse between periods, never adds it.
std::array<double, 6> loop_sensitivity(const ControllerConfig& c) {
  TorsoConfig loop_config;
  loop_config.step_s = c.sensor_period_s;
  loop_config.mass = {1.0, 1.0, 1.0};
  loop_config.command_path = c.command_path;
  loop_config.command_period_s = c.sensor_period_s * c.sensor_steps_per_propagation;
  loop_config.actuator[0].bandwidth_hz = c.loop_bandwidth_hz;
  loop_config.actuator[0].damping = c.loop_damping;
  LinearAxisLoop loop(loop_config, 0);
  const int steps = c.sensor_steps_per_propagation;
  std::array<double, 6> s{};
  for (int period = 0; period < static_cast<int>(s.size()); ++period) {
    double sum = 0.0;
    for (int i = 0; i < steps; ++i) sum += loop.step(period == 0 ? 1.0 : 0.0);
    s[period] = sum / steps;
  }
  const double first = s[0];
  for (double& value : s) value /= first;
  return s;
}

std::string_view to_string(ErrorMode mode) { return mode == ErrorMode::kPaper ? "paper" : "sensitivity"; }

ErrorMode parse_error_mode(std::string_view name) {
  if (name == "paper") return ErrorMode::kPaper;
  if (name == "sensitivity") return ErrorMode::kSensitivity;
  throw std::invalid_argument(cat("unknown error mode \"", name, "\" (expected paper or sensitivity)"));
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
  if (!(loop_bandwidth_hz > 0) || !(loop_damping > 0))
    throw std::invalid_argument(cat("position loop: bandwidth ", loop_bandwidth_hz, " Hz, damping ",
                                    loop_damping, ": both must be > 0"));
  if (!(sensor_period_s > 0))
    throw std::invalid_argument(cat("sensor_period_s: ", sensor_period_s, ": must be > 0"));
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
      parameters_(Published{initial, 0}),
      observed_(Published{initial, 0}),
      states_(kStateRingCapacity,
              2 + config.spec.size() + config.spec.topology.driven() + config.spec.topology.outputs),
      samples_(1 << 14),
      settings_mailbox_(config.learner),
      settings_requested_(config.learner),
      replace_mailbox_(initial),
      learner_(config.spec, (validate_parameters(config.spec, initial), initial), config.learner,
               config.max_window),
      history_(config.spec, config.max_window + 8) {
  effective_window_.store(config_.learner.window);
  effective_eta_.store(config_.learner.eta);
  parameters_.update();  // P's front: the initial set
  current_ = &parameters_.front();
  for (int i = 0; i < kDelaySlots; ++i) {
    pending_y_prev_[i] = Eigen::VectorXd::Zero(n_);
    pending_f_[i] = Eigen::VectorXd::Zero(d_);
  }
  record_.assign(states_.words(), 0);
  read_buffer_.assign(states_.words(), 0);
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
  for (int a = 0; a < 3; ++a) {
    wrench_sum_[a] += m.wrench.force[a];
    wrench_sum_[3 + a] += m.wrench.moment[a];
  }
  encoder_ = m.encoder;
  ++measured_;
}

Command BalanceController::propagate(double now, const std::array<double, 3>& external) {
  if (parameters_.update()) current_ = &parameters_.front();
  if (link_lost_) {
    // Over a lost link: hold the last command, and skip the step, so that the learner sees a
    // gap in the stored states and learns from none of this (its window restarts after).
    link_lost_ = false;
    wrench_sum_ = {};
    measured_ = 0;
    ++step_;
    first_valid_step_ = step_;
    counters_.link_lost_steps.fetch_add(1, std::memory_order_relaxed);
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
  measured_ = 0;
  const double scale = 1.0 / config_.force_scale_N;
  for (int a = 0; a < 3; ++a) {
    const double f = sample.force[a] * scale;
    sample.cost += f * f;
  }

  // The forces of this period are the first consequence of the output of step_ - 1; with the
  // sensitivity mode, the output of step_ - 1 - lookahead_ has now seen all it needs.
  force_[step_ % kDelaySlots] = sample.force;
  if (step_ >= first_valid_step_ + 1 + static_cast<std::uint64_t>(lookahead_))
    record_state(step_ - 1 - lookahead_);

  // eq. 5-8: inputs are the period-mean forces and the encoders, scaled to about [-1, 1].
  for (int a = 0; a < 3; ++a) {
    inputs_[a] = sample.force[a] * scale;
    inputs_[3 + a] = encoder_[a] / config_.stroke_m[a];
  }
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
  last_command_ = command;
  sample.target = command.target;
  sample.position = encoder_;
  sample.external = external;
  sample.version = p.version;
  samples_.write(sample);
  ++step_;
  counters_.propagations.fetch_add(1, std::memory_order_relaxed);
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
    for (int l = 0; l <= lookahead_; ++l) e += sensitivity_[l] * force_[(step + 1 + l) % kDelaySlots][j];
    r[2 + n_ + d_ + j] = bits(config_.error_gain[j] * e);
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
      counters_.history_gaps.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    ++next_state_;
    const std::uint64_t step = r[0];
    if (history_.size() > 0 && step != last_seq_ + 1) {
      history_.clear();
      counters_.history_gaps.fetch_add(1, std::memory_order_relaxed);
    }
    last_seq_ = step;
    const Eigen::Map<const Eigen::VectorXd> y_prev(reinterpret_cast<const double*>(r + 2), n_);
    const Eigen::Map<const Eigen::VectorXd> f(reinterpret_cast<const double*>(r + 2 + n_), d_);
    const Eigen::Map<const Eigen::VectorXd> e(reinterpret_cast<const double*>(r + 2 + n_ + d_), o_);
    history_.push(y_prev, f, e, r[1]);
  }
}

void BalanceController::publish_learner_parameters() {
  Published& next = parameters_.back();
  next.parameters = learner_.parameters();
  next.version = learner_.version();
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

}  // namespace robian
