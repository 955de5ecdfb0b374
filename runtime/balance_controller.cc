#include "runtime/balance_controller.h"

#include "runtime/identification.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/format.h"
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

TdbpttLearner BalanceController::make_learner(const ControllerConfig& c, const Parameters& initial) {
  validate_parameters(c.spec, initial);
  TdbpttLearner learner(c.spec, initial, c.learner, c.max_window);
  if (c.error_mode == ErrorMode::kClosedLoop) learner.set_loop_model(closed_loop_model(c));
  return learner;
}

BalanceController::BalanceController(const ControllerConfig& config, const Parameters& initial)
    : config_((config.validate(), config)),
      n_(config.spec.size()),
      d_(config.spec.topology.driven()),
      o_(config.spec.topology.outputs),
      state_(config.spec),
      inputs_(Eigen::VectorXd::Zero(config.spec.topology.inputs)),
      layout_(StoredRecord::of(config.spec)),
      injector_(config),
      push_model_(
          {push_estimate_loop(config, 0), push_estimate_loop(config, 1), push_estimate_loop(config, 2)}),
      watch_(config),
      parameters_(Published{initial, initial, 0}),
      observed_(Published{initial, initial, 0}),
      states_(kStateRingCapacity, StoredRecord::of(config.spec).words()),
      settings_mailbox_(config.learner),
      settings_requested_(config.learner),
      replace_mailbox_(initial),
      learner_(make_learner(config, initial)),
      history_(config.spec,
               config.max_window + 8 + (learner_.closed_loop() ? learner_.loop_model().lags : 0)),
      guard_(config, initial),
      average_(config.average_updates, initial) {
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
  before_ = initial;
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
  record_values_.assign(static_cast<std::size_t>(layout_.words()), 0.0);
}

void BalanceController::measure(const Measurement& m) noexcept {
  if (m.status & kStatusLinkLost) {  // stale: not a measurement of this period
    link_lost_ = true;
    return;
  }
  if (m.status & kStatusBoardHeld) {  // the board's targets, not ours: no consequence of P's
    board_held_ = true;
    return;
  }
  const std::array<double, 3> tilted = tilted_weight(m, config_.weight_N);
  for (int a = 0; a < 3; ++a) {
    wrench_sum_[a] += m.wrench.force[a];
    wrench_sum_[3 + a] += m.wrench.moment[a];
    tilted_sum_[a] += tilted[a];
  }
  if (m.stance.known && m.stance.fallen) {  // lying: no balance to keep, nothing to learn from
    // The fall's first measurement, the masses at the network's command (a held robot's fall is
    // none's): the fall trip's.
    if (config_.fall_trip && !stood_up_pending_ && network_steered_) {
      counters_.fall_trips.fetch_add(1, std::memory_order_relaxed);
      trip_in_p();
    }
    fallen_ = stood_up_pending_ = true;
    stance_ = m.stance;
    encoder_ = m.encoder;
    ++measured_;
    return;
  }
  // Stood up again at rest, its masses at neutral: P starts afresh, as on a fresh robot. The
  // network's state and the push estimate's model held the fall; the model resumes at the
  // plant's time.
  const bool stood_up = stood_up_pending_;
  if (stood_up) {
    stood_up_pending_ = false;
    state_.reset();
    push_model_.reset_loops();
    counters_.stand_ups.fetch_add(1, std::memory_order_relaxed);
  }
  // The model takes the physics steps the plant took since the last measurement, with the target
  // it had; by the measurement's time, so that the first one (the plant at rest, before any step)
  // and a lost one keep the model in phase with the boards' command ticks. The target is the one
  // the plant says its boards applied where it knows it (a missed tick then is no push), else the
  // one sent. It always runs: the guard's estimate of the no-control cost needs it too.
  {
    const std::array<double, 3>& target = m.applied_known ? m.applied : last_command_.target;
    const double h = config_.model_torso.step_s;
    // A long gap (or a controller that starts on a plant already running, a board that has run
    // since its start): resume at the plant's time, the boards' command tick in phase with its.
    if (stood_up ||
        std::abs(m.time - push_model_time_) > 100 * h) {  // (backwards too: a board that restarted)
      push_model_time_ = m.time - h;
      push_model_.set_phase(std::llround(push_model_time_ / h));
    }
    // A missed tick (status bit 4) fell in the steps since the last measurement: the models'
    // next tick, among these steps, is missed too.
    bool missed = m.status & kStatusTickMissed;
    while (push_model_time_ + 0.5 * h < m.time) {
      push_model_.step(target, missed);
      missed = false;
      push_model_time_ += h;
    }
  }
  encoder_ = m.encoder;
  stance_ = m.stance;
  if (encoder_known_ && m.time > encoder_time_) {  // (a repeated measurement moves nothing)
    for (int a = 0; a < 3; ++a) velocity_[a] = (m.encoder[a] - last_encoder_[a]) / (m.time - encoder_time_);
    velocity_time_ = m.time;
    velocity_known_ = true;
  }
  if (!encoder_known_ || m.time > encoder_time_) last_encoder_ = m.encoder, encoder_time_ = m.time;
  encoder_known_ = true;
  ++measured_;
}

Command BalanceController::propagate(double now, const std::array<double, 3>& external) noexcept {
  counters_.propagations.fetch_add(1, std::memory_order_relaxed);  // every P, a held one too
  // Before the parameters: a watch hold the learner lifted comes with the set it put back.
  const bool watch_held = watch_hold_.load(std::memory_order_acquire);
  const bool guard_held = guard_hold_.load(std::memory_order_acquire);  // (a retry's, the same)
  if (parameters_.update()) current_ = &parameters_.front();
  if (link_lost_ || board_held_ || fallen_) {
    // Over a lost link, or a board that holds its masses (HOLD or stopped, until it is armed
    // again): hold the last command, and skip the step, so that the learner sees a gap in the
    // stored states and learns from none of this (its window restarts after). A fallen robot's
    // masses go to neutral, where its stand-up puts them.
    (link_lost_    ? counters_.link_lost_steps
     : board_held_ ? counters_.board_held_steps
                   : counters_.fallen_steps)
        .fetch_add(1, std::memory_order_relaxed);
    if (fallen_ && !link_lost_ && !board_held_) {
      last_command_ = Command{};
      network_steered_ = false;
      StepSample sample = period_sample(now, external);  // the trace shows it lying
      sample.version = current_->version;
      streams_.samples.write(sample);
      last_step_time_.store(now, std::memory_order_relaxed);
    }
    link_lost_ = board_held_ = fallen_ = false;
    wrench_sum_ = {};
    tilted_sum_ = {};
    push_model_.clear();
    encoder_known_ = velocity_known_ = period_start_known_ = false;
    watch_.restart();
    measured_ = 0;
    ++step_;
    first_valid_step_ = step_;
    return last_command_;
  }
  const Published& p = *current_;

  StepSample sample = period_sample(now, external);
  const double k = measured_ > 0 ? 1.0 / measured_ : 0.0;
  wrench_sum_ = {};
  tilted_sum_ = {};
  const double scale = 1.0 / config_.force_scale_N;
  measured_ = 0;
  for (int a = 0; a < 3; ++a) {
    const double f = sample.force[a] * scale;
    sample.cost += f * f;
  }

  // The forces of this period are the first consequence of the output of step_ - 1; with the
  // sensitivity mode, the output of step_ - 1 - lookahead has now seen all it needs.
  force_[step_ % kDelaySlots] = sample.force;
  const auto lookahead = static_cast<std::uint64_t>(injector_.lookahead());
  if (step_ >= first_valid_step_ + 1 + lookahead) {
    record_state(step_ - 1 - lookahead);
    sample.error = stored_error_;
  }

  // eq. 5-8: inputs are the period-mean forces and the encoders, scaled to about [-1, 1].
  const int cslot = static_cast<int>(step_ % kDelaySlots);
  for (int a = 0; a < 3; ++a) {
    const double push = (sample.force[a] - push_model_.sum()[a] * k) * scale;  // -P / scale, by the model
    const double measured = sample.force[a] * scale;
    step_cost_[cslot][a] = measured * measured;
    step_none_cost_[cslot][a] = push * push;
    inputs_[a] = config_.force_input == ForceInput::kPushEstimate ? push : sample.force[a] * scale;
    inputs_[3 + a] = encoder_[a] / config_.stroke_m[a];
    sample.input[a] = inputs_[a];
  }
  push_model_.clear();
  encoder_estimate(sample.force, scale);
  watch_oscillation(sample.force);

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
  network_steered_ = finite;
  if (guard_held ||
      guard_hold_.load(std::memory_order_relaxed)) {  // the guard found nothing better than none
    command = Command{};
    counters_.guard_held_steps.fetch_add(1, std::memory_order_relaxed);
    network_steered_ = false;
  } else if (watch_.probing() || watch_held || watch_hold_.load(std::memory_order_relaxed)) {
    command = Command{};  // the watch's probe (would the changes die without the loop?), or its trip
    network_steered_ = false;
  }
  if (const double amplitude = excitation_.load(std::memory_order_relaxed); amplitude > 0) {
    const std::array<double, 3> e = excitation(step_, step_ < excitation_until_ ? amplitude : 0.0);
    for (int a = 0; a < 3; ++a) command.target[a] = e[a] * config_.stroke_m[a];
    network_steered_ = false;
  }
  last_command_ = command;
  sample.target = command.target;
  sample.version = p.version;
  streams_.samples.write(sample);
  last_step_time_.store(now, std::memory_order_relaxed);
  ++step_;
  return command;
}

// The period's sample as measured: its mean wrench (the Measure task ran
// sensor_steps_per_propagation times), the encoders, the push and the stance; the network's part
// is propagate's.
StepSample BalanceController::period_sample(double now,
                                            const std::array<double, 3>& external) const noexcept {
  StepSample sample;
  sample.time = now;
  sample.step = step_;
  const double k = measured_ > 0 ? 1.0 / measured_ : 0.0;
  for (int a = 0; a < 3; ++a) {  // force_less_weight, averaged
    sample.force[a] = wrench_sum_[a] * k - tilted_sum_[a] * k;
    sample.moment[a] = wrench_sum_[3 + a] * k;
  }
  sample.force[1] -= config_.weight_N;
  sample.position = encoder_;
  sample.external = external;
  if (stance_.known) {
    sample.bearing = stance_.bearing;
    sample.fallen = stance_.fallen;
    sample.cop = stance_.cop;
    sample.margin_m = stance_.margin_m;
  }
  return sample;
}

// The stored state of `step`, with its error (ErrorInjector) and its costs, in StoredRecord's
// layout.
void BalanceController::record_state(std::uint64_t step) noexcept {
  const int slot = static_cast<int>(step % kDelaySlots);
  const StoredRecord& at = layout_;
  std::uint64_t* r = record_.data();
  r[StoredRecord::kStep] = step;
  r[StoredRecord::kVersion] = pending_version_[slot];
  for (int i = 0; i < n_; ++i) r[at.y_prev() + i] = bits(pending_y_prev_[slot][i]);
  for (int i = 0; i < d_; ++i) r[at.f() + i] = bits(pending_f_[slot][i]);
  for (int j = 0; j < o_; ++j) {
    const double e = injector_.error(j, step, force_);
    r[at.error() + j] = bits(e);
    stored_error_[j] = e;
  }
  for (int a = 0; a < 3; ++a) {
    r[at.cost() + a] = bits(step_cost_[slot][a]);
    r[at.none() + a] = bits(step_none_cost_[slot][a]);
    r[at.encoder_none() + a] = bits(step_encoder_none_[slot][a]);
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
    const std::uint64_t step = r[StoredRecord::kStep];
    if (history_.size() > 0 && step != last_seq_ + 1) {
      history_.clear();
      if (replay_) replay_->store().restart();
      counters_.history_gaps.fetch_add(1, std::memory_order_relaxed);
    }
    last_seq_ = step;
    // The record's words hold doubles' bits: copied out, not read through a double pointer (which
    // strict aliasing forbids).
    const StoredRecord& at = layout_;
    std::memcpy(record_values_.data(), r, sizeof(double) * record_values_.size());
    const double* values = record_values_.data();  // (its step and version words unused here)
    const Eigen::Map<const Eigen::VectorXd> y_prev(values + at.y_prev(), n_);
    const Eigen::Map<const Eigen::VectorXd> f(values + at.f(), d_);
    const Eigen::Map<const Eigen::VectorXd> e(values + at.error(), o_);
    history_.push(y_prev, f, e, r[StoredRecord::kVersion]);
    if (replay_) replay_->store().observe({y_prev[0], y_prev[1], y_prev[2]});  // the push estimate
    std::array<double, 9> costs;
    std::copy_n(values + at.cost(), costs.size(), costs.begin());
    if (!guard_.enabled()) continue;
    const FallbackGuard::Judged judged =
        guard_.add(costs, learner_.parameters(), guard_hold_.load(std::memory_order_relaxed));
    if (judged.judged) {
      counters_.guard_windows.fetch_add(1, std::memory_order_relaxed);
      counters_.guard_last_ratio.store(judged.ratio, std::memory_order_relaxed);
    }
    if (judged.new_best) counters_.guard_new_best.fetch_add(1, std::memory_order_relaxed);
  }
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
  streams_.learn_samples.write(s);
}

void BalanceController::publish_learner_parameters() {
  Published& next = parameters_.back();
  next.parameters = learner_.parameters();
  next.version = learner_.version();
  next.average = average_.add(next.parameters);  // (the set itself without an average)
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
