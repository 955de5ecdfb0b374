// The paper's experiment (§6) on the simulated torso, and its report.
//
//   1. stand still, the network running, learning off (the paper's learning starts at 4.5 s);
//   2. the learning stage under the push schedule (default 120 s);
//   3. freeze and store the network;
//   4. steering: the frozen network on a fresh torso under a fresh schedule of the same kind;
//   5. the same steering schedule with no controller (the masses at neutral), with the
//      certified reflex (reference/reflex.h) and with the oracle
//      (reference/reference_controllers.h).
// Every figure is taken from the 1 kHz sensor, less the trunk's weight (force_less_weight). A
// second error-injection mode can run alongside (learning and steering again), for a side-by-side
// report.
// The settings: experiment_config.h; the report: experiment_report.h.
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
#include "plant/plant.h"
#include "runtime/balance_controller.h"
#include "runtime/experiment_config.h"
#include "runtime/experiment_report.h"

namespace robian {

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

// Thrown by run_experiment when ExperimentOptions::stop was set.
struct ExperimentInterrupted : std::runtime_error {
  ExperimentInterrupted() : std::runtime_error("the experiment was interrupted") {}
};

ExperimentReport run_experiment(const ExperimentConfig& config, const ExperimentOptions& options);

// The settings a frozen network steers `config`'s plant with: controller_config's, and with
// identification the loop model the stand stage finds on a fresh plant in lockstep, as
// run_experiment's learning and --steer-only runs find it (a bench that steers by itself).
ControllerConfig steering_settings(const ExperimentConfig& config);

}  // namespace robian
