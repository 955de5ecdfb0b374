// The paper's experiment (§6) on the simulated torso, and its report.
//
//   1. stand still, the network running, learning off (the paper's learning starts at 4.5 s);
//   2. the learning stage under the push schedule (default 120 s);
//   3. freeze and store the network;
//   4. steering: the frozen network on a fresh torso under a fresh schedule of the same kind;
//   5. the same steering schedule with no controller (the masses at neutral), with the
//      certified reflex (plant/reference/reflex.h) and with the oracle
//      (plant/reference/reference_controllers.h).
// Every figure is taken from the 1 kHz sensor (F_Y less the trunk's weight). A second error-
// injection mode can run alongside (learning and steering again), for a side-by-side report.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/ctrnn.h"
#include "engine/runtime/balance_controller.h"
#include "engine/runtime/identification.h"
#include "engine/runtime/schedulers.h"
#include "engine/telemetry/reference_curves.h"
#include "engine/telemetry/telemetry.h"
#include "plant/plant.h"
#include "plant/pushes.h"
#include "plant/reference/reflex.h"
#include "plant/torso_config.h"

namespace robian {

struct ExperimentConfig {
  std::filesystem::path source;  // the file it came from, for messages
  // The experiment file's document this was read from, its plant and pushes named by absolute
  // paths. Every override goes through it (with_settings: the command line's, the workbench's),
  // so that report.json's "experiment" is what ran: `robian run --config` runs it again unchanged.
  nlohmann::json document;
  std::uint64_t seed = 1;  // network, push schedules and sensor noise derive from it
  // Another seed for a config built in code (a file's goes through with_settings): the seed, the
  // push schedules' and, if there is one, the document's.
  void reseed(std::uint64_t s);
  TorsoConfig torso;
  PushScheduleConfig pushes;  // the learning stage's schedule; steering draws a fresh one
  ControllerConfig controller;
  InitRanges init;
  Schedule schedule;
  double stand_s = 4.5, learn_s = 120.0, steer_s = 60.0;
  double steer_quiet_s = 1.0;             // before the first steering push
  std::optional<ErrorMode> compare_mode;  // run this mode too, side by side
  double learning_curve_window_s = 10.0;
  ReflexOptions reflex;  // the reflex reference's class (period_s: the propagation period)
  // The controller's loop model (ControllerConfig::loop_model) is the torso's, times these.
  double model_mass_scale = 1.0, model_bandwidth_scale = 1.0;
  // The loop model's command delay (s), instead of the torso file's: a plant behind a link.
  std::optional<double> model_delay_s;
  // Identify the loop model's command delay from the plant's response while it stands
  // (engine/runtime/identification.h): the stand stage commands the excitation, and learning and
  // steering take the delay found. Over a link, what its model must know.
  bool identify_delay = false;
  // ... and each axis's loop bandwidth and moving mass (identification.h): a plant the torso
  // file does not describe (error.model.identify_loop).
  bool identify_loop = false;
  static constexpr double kIdentifyAmplitude = 0.02;  // of each stroke
  static constexpr double kIdentifyMaxDelay_s = 0.03;

  void validate() const;  // throws std::invalid_argument naming the field
};

// The controller's settings for a run of `config` with error mode `mode`: the file's, with what
// the torso and the schedule imply (periods, weight, strokes, the loop model, its error scales).
ControllerConfig controller_config(const ExperimentConfig& config, ErrorMode mode);

// Reads a "robian-experiment" file (docs/experiment.md); the plant and push files it names are
// read relative to it. Throws FileError naming the file, the field and the value.
ExperimentConfig load_experiment(const std::filesystem::path& path);
// The same for a document already parsed (robian sweep checks each point's before it runs):
// `path` names it in errors and its directory is where relative file names are read from.
ExperimentConfig parse_experiment(const nlohmann::json& root, const std::filesystem::path& path);

// Sets the setting at `key_path` ("learning.eta", "stages.learn_s") of an experiment document to
// `value`, making the objects on its way: what an override of the file does to the document.
void set_setting(nlohmann::json& document, std::string_view key_path, nlohmann::json value);

// `base` with `settings` (key path, value) written into its document and the document read again:
// the file's checks and messages for every change (the workbench's fields, its --seed), and a
// document that stays what runs. Throws FileError naming the key, and changes nothing. No
// settings: `base` as it is.
using Settings = std::vector<std::pair<std::string, nlohmann::json>>;
ExperimentConfig with_settings(const ExperimentConfig& base, const Settings& settings);

struct ExperimentOptions {
  bool realtime = false;
  // Also run none, the reflex and the oracle on the learning schedule, for the learning curve's
  // reference levels (report.json: learning_curve.references); about 1.5 s more of one core.
  bool reference_curves = false;
  // None, the reflex and the oracle beside the learned controller (never over the link, whose
  // pushes are the board's). Off for measurements of the real-time tasks alone: the references'
  // thread shares the machine with them.
  bool references = true;
  // reflex_long and the onset oracle beside the references (docs/experiment.md, "The
  // yardsticks"): reflex_long's design, on a schedule five times as long, is the references'
  // longest job (about 3 s). robian run asks for them; off here so that the tests of other
  // things do not pay for them.
  bool yardsticks = false;
  // The references after the learned controller on the caller's thread instead of beside it on a
  // thread of their own: the same results on one core (a sweep runs one point per core).
  bool single_thread = false;
  // (The settings' overrides, a seed, eta, the stages' lengths..., are the config's: with_settings.)
  std::optional<Parameters> steer_network;    // steer only, with this network frozen
  std::optional<Parameters> initial_network;  // learn from this network instead of Table III
  std::filesystem::path trace_csv;            // empty: no trace
  std::filesystem::path learning_csv;         // empty: no learning record (trace.h's LearningWriter)
  // Not empty: the references' steering runs as traces in this directory (references.h,
  // ReferenceRuns::trace_dir), none's included.
  std::filesystem::path reference_traces;
  // Runs the learned controller on this plant instead of a simulated torso (a board over the
  // link; real time only). Its pushes are the board's, and no references are run, unless
  // plant_takes_pushes.
  std::function<std::unique_ptr<Plant>()> plant_factory;
  // The factory's plant applies the experiment's pushes (robian-board --client-pushes): the run
  // pushes it on the experiment's schedules, each stage's from the plant's time at its start, and
  // the references run as in simulation (on the torso file, in lockstep), so that the same seed
  // can be compared over the link and in lockstep.
  bool plant_takes_pushes = false;
  // stage ("stand", "learn", "steer", ...) and its completed fraction, from the caller's thread
  std::function<void(const std::string&, double)> progress;
  // Every step sample of the learned controller's run (the primary mode's: what trace.csv holds),
  // with its experiment time and stage number as the trace writes them (0 stand, 1 learning,
  // 2 steering), from the caller's thread between periods: a live view (the workbench's scopes).
  std::function<void(const StepSample&, double time, int stage)> on_sample;
  // Every learning iteration's record of that run, with its experiment time, likewise.
  std::function<void(const LearnSample&, double time)> on_learn;
  // Set from anywhere (a signal handler) to stop the run: run_experiment then throws
  // ExperimentInterrupted at the next observation of the learned controller's run (every 0.1 s
  // of simulated time at most in lockstep, 0.05 s of wall time in real time), once the
  // references, which run beside it on a thread of their own, have finished.
  const std::atomic<bool>* stop = nullptr;
};

struct ForceFigures {
  std::array<double, 3> rms{}, peak{};  // N, per axis; Y less the weight
};

// The link's state and counters at the end of a run over a board (LinkPlant::status's figures).
struct LinkSummary : LinkReport {
  bool experiment_pushes = false;  // the board applied the experiment's pushes
};

struct ModeResult {
  ErrorMode mode = ErrorMode::kPaper;
  ForceFigures steering;
  std::vector<double> curve_t;                   // end of each learning-curve window (s)
  std::array<std::vector<double>, 3> curve_rms;  // RMS force per window, per axis
  Parameters network;                            // frozen after learning
  std::uint64_t iterations = 0, applied = 0, rejected = 0, missing = 0, history_gaps = 0, non_finite = 0;
  std::uint64_t guard_windows = 0, guard_reverts = 0, guard_new_best = 0;  // the fallback guard
  std::uint64_t guard_holds = 0, guard_held_steps = 0;
  // P steps that held the last command and stored nothing, over every stage: the plant's link
  // was lost, or the board held its masses (HOLD or stopped) until it was armed again.
  std::uint64_t link_lost_steps = 0, board_held_steps = 0;
  bool guard_held_at_end = false;             // learning ended holding: steering held the masses too
  std::optional<IdentifiedDelay> identified;  // identify_delay: what the stand stage found
  // The trip (learning.guard.trip_window_s): windows judged and trips, while learning and while
  // the frozen network steered, and the largest window ratio seen in each.
  std::uint64_t trip_windows = 0, trips = 0, steering_trip_windows = 0, steering_trips = 0;
  double trip_max_ratio = 0.0, steering_trip_max_ratio = 0.0;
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

// Thrown by run_experiment when ExperimentOptions::stop was set.
struct ExperimentInterrupted : std::runtime_error {
  ExperimentInterrupted() : std::runtime_error("the experiment was interrupted") {}
};

ExperimentReport run_experiment(const ExperimentConfig& config, const ExperimentOptions& options);

// The summary's table (docs/experiment.md, "The summary"), from a report's JSON: a row per
// controller of the steering stage, none first, then the learned controller and the references
// the report holds, each with its RMS force and, but for none, its reduction against none. What
// `robian run` prints and the workbench shows; empty when the report has no references. A report
// that lacks a field it needs throws nlohmann::json::exception.
struct SummaryRow {
  std::string name;
  std::array<double, 3> rms{};
  std::optional<std::array<double, 3>> reduction_pct;
};
std::vector<SummaryRow> summary_rows(const nlohmann::json& report);

// What a reader of the figures must know: an axis at the sensor-noise floor (no control's RMS
// below kNoiseFloorFactor times the sensor's noise), a reference worse than none on an axis.
inline constexpr double kNoiseFloorFactor = 1.5;
std::vector<std::string> reference_warnings(const ExperimentReport& report);

// The reduction of `with` against `without`, in percent of `without`.
double reduction_pct(double without, double with);

}  // namespace robian
