// What an experiment reports (report.json, docs/experiment.md "The report"): the steering
// stage's figures for the learned controller and the references, the learning's counters, the
// timing, the link's state; the summary's table and its warnings.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/ctrnn.h"
#include "plant/plant.h"
#include "reference/reflex.h"
#include "runtime/experiment_config.h"
#include "runtime/identification.h"
#include "telemetry/reference_curves.h"
#include "telemetry/telemetry.h"

namespace robian {

// How a robot with feet stood through a stage (Measurement::stance); none for a trunk bolted
// down or a board over the link.
struct BalanceFigures {
  std::uint64_t falls = 0;
  double first_fall_s = -1.0;                                     // from the stage's start; -1: it never fell
  double min_margin_m = std::numeric_limits<double>::infinity();  // the CoP's least, while standing
  double lifted_s = 0.0;                                          // standing with a foot off the ground
  double sliding_s = 0.0;                                         // with a sole sliding
  double fallen_s = 0.0;                                          // lying, before it stood up again
  // Each fall (the first 1000): when it began (from the stage's start) and the push that began
  // last before it (its index in the stage's schedule; -1 none, or no schedule known).
  std::vector<double> fall_times_s;
  std::vector<int> fall_pushes;
};

struct ForceFigures {
  std::array<double, 3> rms{}, peak{};  // N, per axis, less the trunk's weight (force_less_weight)
  std::optional<BalanceFigures> balance;
};

// The link's state and counters at the end of a run over a board (LinkPlant::status's figures).
struct LinkSummary : LinkReport {
  bool experiment_pushes = false;  // the board applied the experiment's pushes
};

struct ModeResult {
  ErrorMode mode = ErrorMode::kPaper;
  ForceFigures steering;
  std::optional<BalanceFigures> learning_balance;  // the learning stage's, on a robot with feet
  std::vector<double> curve_t;                     // end of each learning-curve window (s)
  std::array<std::vector<double>, 3> curve_rms;    // RMS force per window, per axis
  Parameters network;                              // frozen after learning
  std::uint64_t iterations = 0, applied = 0, rejected = 0, missing = 0, history_gaps = 0, non_finite = 0;
  std::uint64_t guard_windows = 0, guard_reverts = 0, guard_new_best = 0;  // the fallback guard
  std::uint64_t guard_holds = 0, guard_held_steps = 0;
  // P steps that held the last command and stored nothing, over every stage: the plant's link
  // was lost, or the board held its masses (HOLD or stopped) until it was armed again.
  std::uint64_t link_lost_steps = 0, board_held_steps = 0;
  std::uint64_t fallen_steps = 0, stand_ups = 0;  // P's steps with the robot lying, and its stand-ups
  bool guard_held_at_end = false;                 // learning ended holding: steering held the masses too
  std::optional<IdentifiedDelay> identified;      // identify_delay: what the stand stage found
  // The trip (learning.guard.trip_window_s): windows judged and trips, while learning and while
  // the frozen network steered, and the largest window ratio seen in each.
  std::uint64_t trip_windows = 0, trips = 0, steering_trip_windows = 0, steering_trips = 0;
  double trip_max_ratio = 0.0, steering_trip_max_ratio = 0.0;
  // The oscillation watch (learning.guard.oscillation_s): its probes and its trips (in `trips`
  // too), while learning and while the frozen network steered.
  std::uint64_t guard_retries = 0;  // learning.guard.retry_s: holds lifted with replay's set
  std::uint64_t oscillation_probes = 0, oscillation_trips = 0, steering_oscillation_probes = 0,
                steering_oscillation_trips = 0;
  // The fall trip (learning.guard.fall_trip): falls under the network, while learning and steering.
  std::uint64_t fall_trips = 0, steering_fall_trips = 0;
  // Replay (learning.replay): steps accepted and rejected, deadline stops, rollouts, episodes
  // stored per class (X, Y, Z, quiet), the last held-out cost and the replay step at the end.
  bool replay = false;
  std::uint64_t replay_accepted = 0, replay_rejected = 0, replay_deadline_stops = 0, replay_rollouts = 0;
  std::array<std::uint64_t, 4> replay_stored{};
  double replay_holdout_cost = 0.0, replay_eta = 0.0, replay_batch_ratio = 0.0;
  TimingSummary timing;
  std::uint64_t lost_telemetry = 0;
  std::vector<std::string> warnings;
  std::optional<LinkSummary> link;  // over the link: the client's view after steering
};

class BalanceController;
// The learning stage's counters into `result`, as the learner left them (the steering's are the
// run's): iterations, updates, the guards', replay's (`replay`: it was on).
void record_learning(const BalanceController& learner, bool replay, ModeResult& result);
// A controller's P gaps into `result`'s sums: lost link, held board, lying robot, stand-ups.
void record_gaps(const BalanceController& controller, ModeResult& result);

struct ExperimentReport {
  ExperimentConfig config;
  bool realtime = false;
  bool steer_only = false;
  ModeResult primary;
  std::optional<ModeResult> compared;
  ForceFigures none, reflex, oracle;
  std::optional<ForceFigures> reflex_long, onset_oracle;  // references.h; absent if not run
  bool oracle_certified = false;
  ReflexDesign reflex_design;
  std::optional<ReferenceCurves> reference_curves;  // none, reflex, oracle per learning-curve window
  bool references = true;  // none, reflex and oracle ran (false over the link, or turned off)
  // The primary experiment: stand, learning and the learned controller's steering, plus the
  // three reference steerings when they ran.
  double simulated_s = 0.0, wall_s = 0.0;
  double total_wall_s = 0.0;  // everything, the compared mode included

  nlohmann::json to_json() const;
};

// The summary's table (docs/experiment.md, "The summary"), from a report's JSON: a row per
// controller of the steering stage, none first, then the learned controller and the references
// the report holds, each with its RMS force and, but for none, its reduction against none. What
// `robian run` prints and the workbench shows; empty when the report has no references. A report
// that lacks a field it needs throws nlohmann::json::exception.
struct SummaryRow {
  std::string name;
  std::array<double, 3> rms{};
  std::optional<std::array<double, 3>> reduction_pct;
  std::optional<BalanceFigures> balance;  // on a robot with feet
};
std::vector<SummaryRow> summary_rows(const nlohmann::json& report);

// What a reader of the figures must know: an axis at the sensor-noise floor (no control's RMS
// below kNoiseFloorFactor times the sensor's noise), a reference worse than none on an axis.
inline constexpr double kNoiseFloorFactor = 1.5;
std::vector<std::string> reference_warnings(const ExperimentReport& report);

// The reduction of `with` against `without`, in percent of `without`.
double reduction_pct(double without, double with);

}  // namespace robian
