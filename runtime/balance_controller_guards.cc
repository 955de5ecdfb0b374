// The balance controller's guards (balance_controller.h, docs/experiment.md "Guards"): on P's
// side the trip's encoder estimate and the oscillation watch, on the learner's the fallback
// guard's verdicts and the retry after a hold. One class with balance_controller.cc, split by job.
#include <cmath>
#include <limits>

#include "runtime/balance_controller.h"

namespace robian {

// The encoders' estimate of this period's push, eq. 18 with the trunk locked: along each axis
// the sensor force is its mass's m a less the push, and the period's mean acceleration is the
// change of the mass's velocity over the period (from the encoders, sample to sample) over its
// length. It needs the masses only: no model of the loop, its boards or a link's delay. The
// encoders' quantisation makes it noisier than the model's, never biased by the network's own
// force. The trip judges by it, and the guard checks the model's estimate against it.
void BalanceController::encoder_estimate(const std::array<double, 3>& force, double scale) noexcept {
  const int slot = static_cast<int>(step_ % kDelaySlots);
  const bool known = velocity_known_ && period_start_known_ && velocity_time_ > period_start_time_;
  if (known) {
    const double span = velocity_time_ - period_start_time_;
    for (int a = 0; a < 3; ++a) {
      const double acceleration = (velocity_[a] - period_start_velocity_[a]) / span;
      const double push = (force[a] - config_.model_torso.mass[a] * acceleration) * scale;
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
  const double floor_N = config_.trip_floor_N;  // as an RMS force over the window
  const double floor = floor_N * floor_N * scale * scale * trip_steps_;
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

void BalanceController::watch_oscillation(const std::array<double, 3>& force) noexcept {
  // Held masses, or the identification's excitation in their place: nothing of the loop's own.
  const bool held = guard_hold_.load(std::memory_order_relaxed) ||
                    watch_hold_.load(std::memory_order_relaxed) ||
                    excitation_.load(std::memory_order_relaxed) > 0;
  switch (watch_.add(force, held)) {
    case OscillationWatch::Action::kProbe:
      counters_.oscillation_probes.fetch_add(1, std::memory_order_relaxed);
      break;
    case OscillationWatch::Action::kTrip:
      counters_.oscillation_trips.fetch_add(1, std::memory_order_relaxed);
      trip_in_p();
      break;
    case OscillationWatch::Action::kRelease:
    case OscillationWatch::Action::kNone:
      break;
  }
}

void BalanceController::trip_in_p() noexcept {
  if (guard_.enabled() && learning()) {
    // While learning, the guard's answer to a bad stretch: its best set back, or a hold if
    // that did not help before. P holds the masses until the learner has decided.
    watch_hold_.store(true, std::memory_order_relaxed);
    trip_found_.store(true, std::memory_order_release);
  } else {
    guard_hold_.store(true, std::memory_order_relaxed);
    counters_.trips.fetch_add(1, std::memory_order_relaxed);
  }
}

void BalanceController::retry_after_hold() {
  if (!retrying()) {
    hold_since_ = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  const double now = last_step_time_.load(std::memory_order_relaxed);
  if (std::isnan(hold_since_)) {
    // The hold begins: what replay stored before it was the held-off set's stretch; it learns
    // from the held robot's pushes, whose estimate is exact with the masses still.
    hold_since_ = now;
    if (replay_) replay_->store().clear();
    return;
  }
  if (now - hold_since_ < config_.retry_s) return;
  guard_.retry(learner_.parameters());
  history_.clear();
  average_.restart();
  publish_learner_parameters();
  guard_hold_.store(false, std::memory_order_release);  // after the set P will take with it
  hold_since_ = std::numeric_limits<double>::quiet_NaN();
  counters_.guard_retries.fetch_add(1, std::memory_order_relaxed);
}

bool BalanceController::apply_guard() {
  if (trip_found_.exchange(false, std::memory_order_acquire)) {
    guard_.report_trip();
    // The episodes stored before a trip hold the loop's own motion (or a fall's) as pushes.
    if (replay_) replay_->store().clear();
  }
  switch (guard_.take()) {
    case FallbackGuard::Verdict::kNone:
      return false;
    case FallbackGuard::Verdict::kHold:
      // No set has been better than the limit, the initial one included: hold the masses at
      // neutral (the no-control level) and stop learning, until a reset or a load.
      guard_hold_.store(true, std::memory_order_relaxed);
      watch_hold_.store(false, std::memory_order_relaxed);  // a watch's hold, if any, is the guard's now
      counters_.guard_holds.fetch_add(1, std::memory_order_relaxed);
      return false;
    case FallbackGuard::Verdict::kRevert:
      break;
  }
  learner_.reset_parameters(guard_.best());
  history_.clear();
  average_.restart();  // the sets that made the bad stretch leave the average
  counters_.guard_reverts.fetch_add(1, std::memory_order_relaxed);
  return true;
}

}  // namespace robian
