// The experiment's scenario and its references: the torso and the push schedules an experiment
// runs on, and the reference controllers run on its steering schedule beside the learned one
// (none, the reflex, the oracle). The experiment, the room study (bench/room_study.cc) and the
// workbench's references table all run exactly this.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <string_view>
#include <vector>

#include "plant/plant.h"
#include "plant/pushes.h"
#include "plant/torso_config.h"
#include "reference/reflex.h"
#include "runtime/experiment_report.h"

namespace robian {

// The references on the steering schedule, each on a fresh torso at the sensor rate, in
// lockstep: none (the masses held), the reflex (reference/reflex.h: designed on the learning
// stage's pushes, then run closed-loop) and the oracle (reference/reference_controllers.h, which
// streams its plan to the position loops at the sensor rate, past the boards' command path:
// the limit of the actuators). The experiment and the room study (bench/room_study.cc) run
// exactly this.

struct References {
  ForceFigures none, reflex, oracle;
  // RMS per window of the learning stage (ExperimentConfig::learning_curve_window_s, from the
  // stage's start, as the experiment's learning curve), on the learning schedule: the levels a
  // learning curve is read against. If asked (ReferenceRuns::learning_curves).
  std::optional<ReferenceCurves> learning_curves;
  std::optional<ForceFigures> onset_oracle;  // the oracle without lead (OracleController), if asked
  // The reflex's class designed on a long schedule of the same distribution (kLongReflexFactor
  // times the stand and learning stages, a seed of its own) instead of the learning stage's own
  // pushes: the out-of-sample yardstick, if asked.
  std::optional<ForceFigures> reflex_long;
  ReflexDesign reflex_design;
  bool oracle_certified = false;
  double design_wall_s = 0.0, wall_s = 0.0;
};
struct ReferenceRuns {
  bool none = true;             // run none too (the experiment runs it on its other thread)
  bool onset_oracle = false;    // and the onset oracle (the causal ceiling of the room study)
  bool reflex_long = false;     // and reflex_long
  bool learning_curves = true;  // and none, the reflex and the oracle on the learning schedule
  // Not empty: each reference's steering run as a trace (runtime/trace.h, trace.csv's
  // columns) in this directory: reference-none.csv (if none runs here), reference-reflex.csv,
  // reference-oracle.csv; their times from trace_offset_s (the steering stage's start in the
  // learned controller's trace), so that they overlay it.
  std::filesystem::path trace_dir = {};
  double trace_offset_s = 0.0;
};
// A reference's trace file in ReferenceRuns::trace_dir: "reference-<name>.csv".
std::filesystem::path reference_trace_path(const std::filesystem::path& dir, std::string_view name);
References run_references(const ExperimentConfig& config, ReferenceRuns runs = {});
// reflex_long's schedule: this many times the stand and learning stages, seed + kLongReflexSeed.
inline constexpr double kLongReflexFactor = 5.0;
inline constexpr std::uint64_t kLongReflexSeed = 7919;
// Any controller on the steering schedule, as the references run: a fresh plant (`torso`, on the
// experiment's legs if it has them), lockstep, the controller called at every physics step.
// With a `trace` path, its steps go there as a reference's trace does (times from trace_offset_s).
ForceFigures run_on_steering(const ExperimentConfig& config, const TorsoConfig& torso,
                             const std::function<Command(const Measurement&)>& controller,
                             const std::filesystem::path& trace = {}, double trace_offset_s = 0.0);

// The torso an experiment runs on: its file's, with the experiment's seed for the sensor noise
// and the boards' command period set to the propagation period. Every torso of a run (the
// learned controller's, the references', the workbench's session) comes from here.
TorsoConfig experiment_torso(const ExperimentConfig& config);
// The plant it runs on: that torso, on the experiment's legs if its plant file is a biped's.
PlantConfig experiment_plant(const ExperimentConfig& config);

// The learning stage's and the steering stage's push schedules of an experiment.
PushScheduleConfig learning_schedule(const ExperimentConfig& config);
PushScheduleConfig steering_schedule(const ExperimentConfig& config);

}  // namespace robian
