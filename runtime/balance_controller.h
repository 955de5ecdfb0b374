// The balance controller of §2 and §6 as task code: the Measure, Propagation (P) and Learning
// (A, B, C, D) tasks of §5, with nothing in them about threads or clocks. A scheduler
// (runtime/schedulers.h) calls them, on one thread (lockstep) or two (real time).
//
//   measure(m)       Measure task, every sensor period: accumulates the sensor readings.
//   propagate(...)   P, every propagation period: the period's mean wrench and the encoders
//                    in, eq. 5-8 one step, target positions out. Publishes the stored state of
//                    the step before (six steps before in the sensitivity mode, whose error
//                    waits for the loop's answer), with its injected error, and a telemetry
//                    sample.
//   learn(...)       A, B, C, D, every learning period: photograph the stored states, back-
//                    propagate, compute the gradient, publish the new parameter set.
//
// The two sides share no lock. P reads the newest parameter set from a triple buffer at the
// start of each step, so D's parameters take effect only between two propagations, and P
// never waits on the learner. The stored states go from P to the learner through a broadcast
// ring: the photograph copies only whole, published steps, so it can never see a step being
// written (§5.2's semaphore guarantee, without the wait). P allocates nothing, takes no lock,
// does no I/O and throws nothing (measure() and propagate() are noexcept). Its parts (the error
// injector, the stored record's layout, the fallback guard, the parameter average) are in
// runtime/controller_parts.h, its settings and their loop models in controller_config.h.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>

#include "engine/ctrnn.h"
#include "engine/history.h"
#include "engine/loop_model.h"
#include "engine/replay.h"
#include "engine/tdbptt.h"
#include "plant/linear_loop.h"
#include "plant/plant.h"
#include "runtime/controller_config.h"
#include "runtime/controller_parts.h"
#include "telemetry/lockfree.h"
#include "telemetry/streams.h"
#include "telemetry/telemetry.h"

namespace robian {

// The counters a supervisor shows; each written by one task, read by anyone.
struct ControllerCounters {
  std::atomic<std::uint64_t> propagations{0};  // every P, those that held their command included
  std::atomic<std::uint64_t> learning_iterations{0};
  std::atomic<std::uint64_t> applied{0}, rejected{0}, missing_parameters{0}, short_history{0};
  std::atomic<std::uint64_t> non_finite_outputs{0};  // P held the last command instead
  std::atomic<std::uint64_t> history_gaps{0};        // stored states lost to a lapping writer
  std::atomic<std::uint64_t> link_lost_steps{0};     // P held the command: the plant link was lost
  std::atomic<std::uint64_t> board_held_steps{0};    // P held the command: the board was not running
  std::atomic<std::uint64_t> fallen_steps{0};        // P held the masses at neutral: the robot lay fallen
  std::atomic<std::uint64_t> stand_ups{0};           // P started afresh on a robot stood up again
  // The fallback guard: windows judged, reverts to the best set, new best sets, holds at neutral
  // (nothing better than none was ever seen) and the steps P held; and the last
  // judged window's cost over the estimated no-control cost (NaN before the first).
  std::atomic<std::uint64_t> guard_windows{0}, guard_reverts{0}, guard_new_best{0};
  std::atomic<std::uint64_t> guard_holds{0}, guard_held_steps{0};  // holds at neutral, P steps held
  std::atomic<double> guard_last_ratio{std::numeric_limits<double>::quiet_NaN()};
  // The trip: windows judged, trips (each a hold at neutral), the last window's worst ratio.
  std::atomic<std::uint64_t> trip_windows{0}, trips{0};
  std::atomic<double> trip_last_ratio{std::numeric_limits<double>::quiet_NaN()}, trip_max_ratio{0.0};
  // The oscillation watch: probes (short holds to see whether the loop made the changes) and
  // trips (it did: while learning, the guard's revert; otherwise a hold at neutral, counted in
  // `trips` too).
  std::atomic<std::uint64_t> oscillation_probes{0}, oscillation_trips{0};
  // The fall trip (fall_trip): falls while the masses moved at the network's command, each a trip
  // as the watch's (a hold at neutral counted in `trips` too, or while learning the guard's answer).
  std::atomic<std::uint64_t> fall_trips{0};
  // Retries (retry_s): holds lifted with the set replay learnt while the robot was held.
  std::atomic<std::uint64_t> guard_retries{0};
  // Replay: steps accepted and rejected by the held-out test, replay stopped by the real-time
  // deadline, episodes rolled out, episodes stored per class (X, Y, Z, quiet); the held-out
  // imagined cost of the set kept, the last minibatch's cost and the replay step now.
  std::atomic<std::uint64_t> replay_accepted{0}, replay_rejected{0}, replay_deadline_stops{0};
  std::atomic<std::uint64_t> replay_rollouts{0};
  std::array<std::atomic<std::uint64_t>, 4> replay_stored{};
  std::atomic<double> replay_holdout_cost{std::numeric_limits<double>::quiet_NaN()};
  std::atomic<double> replay_batch_cost{std::numeric_limits<double>::quiet_NaN()};
  std::atomic<double> replay_batch_ratio{std::numeric_limits<double>::quiet_NaN()};  // of none's
  std::atomic<double> replay_eta{0.0};

  // Every counter back to its initial value (BalanceController::reset).
  void reset() noexcept;
};

class BalanceController {
 public:
  explicit BalanceController(const ControllerConfig& config, const Parameters& initial);

  const ControllerConfig& config() const { return config_; }

  // Back to the state it was constructed in, with `initial` as its parameters: P's state, the
  // learner and its history, the guards, the average, replay, the counters, the requests not yet
  // taken. Only while neither P nor the learner runs (a session's Stop). Its telemetry goes on:
  // streams() and their readers stay as they are, and what follows is what a
  // new controller would write. Throws std::invalid_argument for a set that does not fit its
  // network, and changes nothing then.
  void reset(const Parameters& initial);

  // ---- Measure and P (the propagation thread) ----
  void measure(const Measurement& m) noexcept;
  // One propagation step at time `now` (s); `external` is the known external force, for
  // telemetry only (zero on a real robot). Returns the command to send.
  Command propagate(double now, const std::array<double, 3>& external) noexcept;

  // ---- Learning (the learning thread): stages A to D, timed through `clock` ----
  struct StageTimes {
    double a = 0, b = 0, c = 0, d = 0;  // end of each stage, clock seconds
    double r = 0;                       // end of replay (= d without replay)
  };
  // With replay, `deadline` (clock seconds) stops it in real time: no replay step starts unless
  // the longest one so far would end before it. Lockstep passes +inf: always the configured
  // steps, so that runs stay bit-identical.
  template <typename Clock>
  LearnOutcome learn(Clock&& clock, StageTimes* times = nullptr,
                     double deadline = std::numeric_limits<double>::infinity());

  // ---- Commands (any thread but those two) ----
  // Validated here, then picked up at the start of the next learning iteration; throws
  // std::invalid_argument and changes nothing if invalid.
  void set_learner_settings(const LearnerSettings& s);
  LearnerSettings learner_settings() const;
  // The eta and W_T the learner is using now (a requested change shows here once applied).
  int effective_window() const { return effective_window_.load(std::memory_order_relaxed); }
  double effective_eta() const { return effective_eta_.load(std::memory_order_relaxed); }
  // The step the next on-line update takes: the effective eta decayed over the updates applied
  // (learning.eta_decay_s); the effective eta itself without a decay.
  double current_eta() const { return current_eta_.load(std::memory_order_relaxed); }
  void set_learning(bool on) { learning_.store(on, std::memory_order_relaxed); }
  // Learning is on when asked and the fallback guard is not holding (a hold ends with a reset or a load).
  bool learning() const {
    return learning_.load(std::memory_order_relaxed) && !guard_hold_.load(std::memory_order_relaxed);
  }
  bool guard_holding() const { return guard_hold_.load(std::memory_order_relaxed); }
  // Holds as the guard does (neutral targets, no learning, until a reset or a load): for a
  // network that steers after a learning stage that ended holding. Any thread.
  void hold_at_neutral() { guard_hold_.store(true, std::memory_order_relaxed); }
  // Identification (runtime/identification.h): P commands the known excitation at this
  // fraction of each stroke instead of the network's outputs, until its step `until` (then
  // neutral targets, so that the masses are at rest when identification ends). Before P runs.
  void set_excitation(double amplitude, std::uint64_t until) {
    excitation_until_ = until;
    excitation_.store(amplitude, std::memory_order_relaxed);
  }
  // A new parameter set (reset or load), validated here and taken by the learning task at its
  // next instance, with learning on or off (the task runs either way; P uses it from the
  // learner's next publication). A run whose RunPlan::learn is false has no learning task and
  // never takes it.
  void replace_parameters(const Parameters& p);
  // The newest parameter set the learner has published (a copy). Any thread but P and L: it
  // takes the command mutex, which a GUI command may hold.
  Parameters parameters() const;
  // What to freeze after learning: the running average of the published sets if the config asks
  // for one (average_updates), else parameters(). Any thread but P and L, as parameters().
  Parameters frozen_parameters() const;
  std::uint64_t parameter_version() const { return published_version_.load(std::memory_order_acquire); }

  const ControllerCounters& counters() const { return counters_; }
  // The controller's telemetry, for its life: its samples, and its tasks' events, which the
  // scheduler running them writes.
  EngineStreams& streams() { return streams_; }

 private:
  struct Published {
    Parameters parameters;
    Parameters average;  // average_updates > 0: the running average, else a copy of parameters
    std::uint64_t version = 0;
  };
  // The learner, in the closed-loop mode with its model when the config asks for it; validates
  // `initial` against the network.
  static TdbpttLearner make_learner(const ControllerConfig& c, const Parameters& initial);
  StepSample period_sample(double now, const std::array<double, 3>& external) const noexcept;
  void record_state(std::uint64_t step) noexcept;
  void take_stored_states();
  void publish_learner_parameters();

  ControllerConfig config_;
  const int n_, d_, o_;

  // P side.
  PropagationState state_;
  const Published* current_ = nullptr;  // P's parameter set: the triple buffer's front
  Eigen::VectorXd inputs_;
  std::array<double, 6> wrench_sum_{};
  std::array<double, 3> tilted_sum_{};  // tilted_weight's, beside the forces' sum
  std::array<double, 3> encoder_{};
  Stance stance_;  // the newest measurement's, for the step sample
  int measured_ = 0;
  bool link_lost_ = false;   // a measurement of this period said the link was lost
  bool board_held_ = false;  // ... or that the board held its masses, not at our targets
  // A robot that has fallen (a plant that knows its stance): nothing to balance until it stands
  // up again, and then nothing of before the fall to go on from.
  bool fallen_ = false, stood_up_pending_ = false;
  std::uint64_t first_valid_step_ = 0;  // steps before it cannot be stored (a skipped step's neighbours)
  Command last_command_;
  std::uint64_t step_ = 0;
  // The last few steps' y_prev, f and version, and the period-mean forces, kept until their
  // errors are known (one period later; more in the sensitivity mode).
  static constexpr int kDelaySlots = ErrorInjector::kSlots;
  std::array<Eigen::VectorXd, kDelaySlots> pending_y_prev_, pending_f_;
  std::array<std::uint64_t, kDelaySlots> pending_version_{};
  ErrorInjector::ForceRing force_{};
  const StoredRecord layout_;
  const ErrorInjector injector_;
  std::vector<std::uint64_t> record_;     // one stored-state record, preallocated
  std::array<double, 3> stored_error_{};  // the error of the last stored state, for the sample
  // kPushEstimate: the loop's model, stepped with the sent targets, and its period's m a.
  PushModel push_model_;
  double push_model_time_ = 0.0;  // the plant time the model has reached
  // Per axis, (F / scale)^2 and (d / scale)^2 of each recent step, d by the model and by the
  // encoders: what the guard and the trip judge by.
  std::array<std::array<double, 3>, kDelaySlots> step_cost_{}, step_none_cost_{}, step_encoder_none_{};
  // The encoders' push estimate: the masses' velocities from the last two measurements, and at
  // the start of this period.
  std::array<double, 3> last_encoder_{}, velocity_{}, period_start_velocity_{};
  double encoder_time_ = 0.0, velocity_time_ = 0.0, period_start_time_ = 0.0;
  bool encoder_known_ = false, velocity_known_ = false, period_start_known_ = false;
  void encoder_estimate(const std::array<double, 3>& force, double scale) noexcept;
  // The trip's window (P's).
  std::array<double, 3> trip_cost_{}, trip_none_{}, trip_none_before_{};
  int trip_steps_ = 0, trip_window_steps_ = 0;
  OscillationWatch watch_;  // P's
  void watch_oscillation(const std::array<double, 3>& force) noexcept;

  // Shared.
  TripleBuffer<Published> parameters_;        // learner -> P
  mutable TripleBuffer<Published> observed_;  // learner -> observers (read under command_mutex_)
  std::atomic<std::uint64_t> published_version_{0};
  BroadcastRing states_;
  EngineStreams streams_;
  std::atomic<double> last_step_time_{0.0};  // P -> the learning task's LearnSample
  std::atomic<bool> learning_{true};
  std::atomic<int> effective_window_{0};
  std::atomic<double> effective_eta_{0.0}, current_eta_{0.0};
  ControllerCounters counters_;
  mutable std::mutex command_mutex_;  // orders command callers among themselves; never taken by P or L
  TripleBuffer<LearnerSettings> settings_mailbox_;
  LearnerSettings settings_requested_;
  TripleBuffer<Parameters> replace_mailbox_;
  std::atomic<bool> replace_pending_{false};

  // Learning side.
  TdbpttLearner learner_;
  History history_;
  std::uint64_t next_state_ = 0;  // next stored-state record to read
  std::uint64_t last_seq_ = 0;
  std::vector<std::uint64_t> read_buffer_;
  std::vector<double> record_values_;  // a stored state's words as doubles, copied out of read_buffer_
  FallbackGuard guard_;
  bool apply_guard();                    // does what the guard asks: true if it put the best set back
  std::atomic<bool> guard_hold_{false};  // learner -> P: send neutral targets
  // P -> learner: the oscillation watch or the fall trip tripped while learning; P holds the masses
  // (watch_hold_) until the learner has put the guard's best set back (or holds for good).
  std::atomic<bool> trip_found_{false}, watch_hold_{false};
  void trip_in_p() noexcept;      // a trip P found (the watch's, a fall's): the answer above, or a hold
  bool network_steered_ = false;  // P's last command was the network's (not a hold, a probe, an excitation)
  // retry_s: P's time when the hold under way began (NaN: none), and the retry after it.
  double hold_since_ = std::numeric_limits<double>::quiet_NaN();
  void retry_after_hold();  // after retry_s of a hold while learning, lifts it with the learner's set
  bool retrying() const {   // held while learning, replay going on for a retry
    return config_.retry_s > 0 && learning_.load(std::memory_order_relaxed) &&
           guard_hold_.load(std::memory_order_relaxed);
  }
  std::atomic<double> excitation_{0.0};  // identification: P's command is the excitation
  std::uint64_t excitation_until_ = 0;
  ParameterAverage average_;
  Parameters before_;  // the learner's set when an iteration began, for its step's norm
  void publish_learn_sample(LearnOutcome outcome, const LearnReport& report, double eta);
  // Replay (config_.replay): its learner and store, the set a step makes, its longest step.
  template <typename Clock>
  int replay(Clock& clock, double deadline);  // returns the steps accepted
  std::unique_ptr<ReplayLearner> replay_;
  Parameters replay_out_;
  double replay_longest_s_ = 0.0;
};

template <typename Clock>
int BalanceController::replay(Clock& clock, double deadline) {
  int accepted = 0;
  const bool timed = deadline < std::numeric_limits<double>::infinity();
  for (int s = 0; s < replay_->settings().steps_per_period; ++s) {
    const double start = timed ? clock() : 0.0;
    if (timed && start + replay_longest_s_ > deadline) {
      counters_.replay_deadline_stops.fetch_add(1, std::memory_order_relaxed);
      break;
    }
    const std::uint64_t before = replay_->episodes_replayed();
    const ReplayOutcome outcome = replay_->step(learner_.parameters(), replay_out_);
    if (timed) replay_longest_s_ = std::max(replay_longest_s_, clock() - start);
    counters_.replay_rollouts.fetch_add(replay_->episodes_replayed() - before, std::memory_order_relaxed);
    if (outcome == ReplayOutcome::kIdle) break;
    if (outcome == ReplayOutcome::kAccepted) {
      learner_.reset_parameters(replay_out_);  // a step's set: finite, T_j >= dt
      publish_learner_parameters();
      counters_.replay_accepted.fetch_add(1, std::memory_order_relaxed);
      ++accepted;
    } else {
      counters_.replay_rejected.fetch_add(1, std::memory_order_relaxed);
    }
    counters_.replay_holdout_cost.store(replay_->last_holdout_cost(), std::memory_order_relaxed);
    counters_.replay_batch_cost.store(replay_->last_batch_cost(), std::memory_order_relaxed);
    counters_.replay_batch_ratio.store(replay_->last_batch_ratio(), std::memory_order_relaxed);
  }
  counters_.replay_eta.store(replay_->eta(), std::memory_order_relaxed);
  for (int c = 0; c < 4; ++c)
    counters_.replay_stored[c].store(replay_->store().stored(c), std::memory_order_relaxed);
  return accepted;
}

template <typename Clock>
LearnOutcome BalanceController::learn(Clock&& clock, StageTimes* times, double deadline) {
  if (settings_mailbox_.update()) {
    learner_.set_settings(settings_mailbox_.front());
    effective_window_.store(learner_.settings().window, std::memory_order_relaxed);
    effective_eta_.store(learner_.settings().eta, std::memory_order_relaxed);
    current_eta_.store(learner_.current_eta(), std::memory_order_relaxed);
  }
  if (replace_pending_.exchange(false, std::memory_order_acq_rel)) {
    replace_mailbox_.update();
    learner_.reset_parameters(replace_mailbox_.front());
    history_.clear();
    guard_hold_.store(false, std::memory_order_relaxed);
    hold_since_ = std::numeric_limits<double>::quiet_NaN();
    trip_found_.store(false, std::memory_order_relaxed);
    watch_hold_.store(false, std::memory_order_relaxed);
    guard_.restart(replace_mailbox_.front());
    average_.restart();  // the average restarts from the new set
    publish_learner_parameters();
  }
  StageTimes t;
  LearnOutcome outcome = LearnOutcome::kShortHistory;
  LearnReport report;
  const double eta = learner_.current_eta();
  before_.flat() = learner_.parameters().flat();  // same size: no allocation
  // A: the temporal photograph.
  take_stored_states();
  if (apply_guard()) {
    publish_learner_parameters();
    watch_hold_.store(false, std::memory_order_release);  // after the set P will take with it
  }
  retry_after_hold();
  const bool online = !replay_ || replay_->settings().online_step;
  const bool enough = online && learning() && learner_.photograph(history_);
  t.a = clock();
  if (enough) {
    outcome = learner_.backpropagate_costs();  // B
    t.b = clock();
    if (outcome != LearnOutcome::kMissingParameters) {
      learner_.compute_gradient();  // C
      t.c = clock();
      report.loss = learner_.loss();
      outcome = learner_.update(&report);  // D
      if (outcome == LearnOutcome::kApplied) {
        publish_learner_parameters();
        current_eta_.store(learner_.current_eta(), std::memory_order_relaxed);  // decayed
      }
    } else {
      t.c = t.b;
    }
    t.d = clock();
  } else {
    t.b = t.c = t.d = t.a;
  }
  if (replay_ && (learning() || retrying())) {
    // Replay instead of the on-line step: the iteration applied a set if a replay step was accepted.
    if (replay(clock, deadline) > 0 && !online) outcome = LearnOutcome::kApplied;
    t.r = clock();
  } else {
    t.r = t.d;
  }
  counters_.learning_iterations.fetch_add(1, std::memory_order_relaxed);
  switch (outcome) {
    case LearnOutcome::kApplied:
      counters_.applied.fetch_add(1, std::memory_order_relaxed);
      break;
    case LearnOutcome::kRejectedNonFinite:
      counters_.rejected.fetch_add(1, std::memory_order_relaxed);
      break;
    case LearnOutcome::kMissingParameters:
      counters_.missing_parameters.fetch_add(1, std::memory_order_relaxed);
      break;
    case LearnOutcome::kShortHistory:
      counters_.short_history.fetch_add(1, std::memory_order_relaxed);
      break;
  }
  publish_learn_sample(outcome, report, eta);
  if (times) *times = t;
  return outcome;
}

}  // namespace robian
