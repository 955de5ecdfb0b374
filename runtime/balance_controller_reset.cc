// BalanceController::reset (runtime/balance_controller.h): the controller put back as it was
// constructed, member by member, but its streams; and its counters'.
#include <algorithm>
#include <limits>

#include "runtime/balance_controller.h"

namespace robian {

void ControllerCounters::reset() noexcept {
  // A counter added to the struct is reset here too: the size says when one was.
  static_assert(sizeof(ControllerCounters) == 38 * 8, "reset() does not know every counter");
  for (auto* c :
       {&propagations,      &learning_iterations, &applied,         &rejected,        &missing_parameters,
        &short_history,     &non_finite_outputs,  &history_gaps,    &link_lost_steps, &board_held_steps,
        &fallen_steps,      &stand_ups,           &guard_windows,   &guard_reverts,   &guard_new_best,
        &guard_holds,       &guard_held_steps,    &trip_windows,    &trips,           &oscillation_probes,
        &oscillation_trips, &guard_retries,       &replay_accepted, &replay_rejected, &replay_deadline_stops,
        &replay_rollouts,   &fall_trips})
    c->store(0, std::memory_order_relaxed);
  for (auto& c : replay_stored) c.store(0, std::memory_order_relaxed);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (auto* c :
       {&guard_last_ratio, &trip_last_ratio, &replay_holdout_cost, &replay_batch_cost, &replay_batch_ratio})
    c->store(nan, std::memory_order_relaxed);
  trip_max_ratio.store(0.0, std::memory_order_relaxed);
  replay_eta.store(0.0, std::memory_order_relaxed);
}

// What the constructor sets, member by member, but the streams: the samples' rings go on, and the
// stored states' ring is skipped to its end (the learner reads from there, as a new one from 0).
void BalanceController::reset(const Parameters& initial) {
  TdbpttLearner learner = make_learner(config_, initial);  // validates: nothing changed yet
  std::lock_guard lock(command_mutex_);
  // P's side.
  state_.reset();
  inputs_.setZero();
  wrench_sum_ = {};
  tilted_sum_ = {};
  encoder_ = {};
  stance_ = Stance{};
  measured_ = 0;
  link_lost_ = board_held_ = fallen_ = stood_up_pending_ = false;
  first_valid_step_ = 0;
  last_command_ = Command{};
  step_ = 0;
  for (int i = 0; i < kDelaySlots; ++i) {
    pending_y_prev_[i].setZero();
    pending_f_[i].setZero();
  }
  pending_version_ = {};
  force_ = {};
  std::fill(record_.begin(), record_.end(), 0);
  stored_error_ = {};
  push_model_.reset_loops();
  push_model_.clear();
  push_model_time_ = 0.0;
  step_cost_ = step_none_cost_ = {};
  for (auto& slot : step_encoder_none_) slot.fill(std::numeric_limits<double>::infinity());
  last_encoder_ = velocity_ = period_start_velocity_ = {};
  encoder_time_ = velocity_time_ = period_start_time_ = 0.0;
  encoder_known_ = velocity_known_ = period_start_known_ = false;
  trip_cost_ = trip_none_ = trip_none_before_ = {};
  trip_steps_ = 0;
  watch_ = OscillationWatch(config_);
  // Shared: the initial set at P's front and the observers', the requests not yet taken dropped.
  parameters_.publish(Published{initial, initial, 0});
  parameters_.update();
  current_ = &parameters_.front();
  observed_.publish(Published{initial, initial, 0});
  published_version_.store(0, std::memory_order_release);
  last_step_time_.store(0.0, std::memory_order_relaxed);
  learning_.store(true, std::memory_order_relaxed);
  effective_window_.store(config_.learner.window);
  effective_eta_.store(config_.learner.eta);
  current_eta_.store(config_.learner.eta);
  counters_.reset();
  settings_mailbox_.update();  // (a request not yet taken: gone)
  settings_requested_ = config_.learner;
  replace_pending_.store(false, std::memory_order_relaxed);
  replace_mailbox_.update();
  // The learner's side.
  learner_ = std::move(learner);
  history_.clear();
  next_state_ = states_.written();
  last_seq_ = 0;
  guard_ = FallbackGuard(config_, initial);
  guard_hold_.store(false, std::memory_order_relaxed);
  trip_found_.store(false, std::memory_order_relaxed);
  watch_hold_.store(false, std::memory_order_relaxed);
  network_steered_ = false;
  hold_since_ = std::numeric_limits<double>::quiet_NaN();
  excitation_.store(0.0, std::memory_order_relaxed);
  excitation_until_ = 0;
  average_ = ParameterAverage(config_.average_updates, initial);
  before_ = initial;
  if (replay_) {
    replay_ = std::make_unique<ReplayLearner>(config_.spec, replay_model(config_), *config_.replay,
                                              config_.learner, initial);
    replay_out_ = initial;
  }
  replay_longest_s_ = 0.0;
}

}  // namespace robian
