#include "runtime/references.h"

#include <cmath>
#include <optional>
#include <utility>

#include "base/format.h"
#include "runtime/trace.h"

#include "base/monotonic_clock.h"
#include "plant/ode_torso.h"
#include "reference/reference_controllers.h"
#include "runtime/force_stats.h"

namespace robian {

namespace {

// A reference's run as trace rows, per propagation period as the learned controller's P writes
// them: the period's mean wrench (the force less the trunk's weight, as force_less_weight), the
// command and the encoders at its last sensor step, the push; its outputs are the targets over the
// strokes, its inputs and errors 0.
class PeriodTrace {
 public:
  PeriodTrace(const std::filesystem::path& path, const ExperimentConfig& c, double offset)
      : writer_(path),
        offset_(offset),
        steps_(c.schedule.sensor_per_propagation),
        controller_(controller_config(c, c.controller.error_mode)) {}
  void add(long k, const Measurement& m, const Command& command, const std::array<double, 3>& push) {
    const std::array<double, 3> tilted = tilted_weight(m, controller_.weight_N);
    for (int i = 0; i < 3; ++i) {
      sum_[i] += m.wrench.force[i], sum_[3 + i] += m.wrench.moment[i];
      tilted_[i] += tilted[i];
    }
    ++count_;
    if (k % steps_ != 0) return;
    StepSample s;
    s.time = m.time;
    s.step = static_cast<std::uint64_t>(k / steps_);
    const double scale = 1.0 / controller_.force_scale_N;
    for (int a = 0; a < 3; ++a) {
      s.force[a] = sum_[a] / count_ - tilted_[a] / count_ - (a == 1 ? controller_.weight_N : 0.0);
      s.moment[a] = sum_[3 + a] / count_;
      s.target[a] = command.target[a];
      s.output[a] = command.target[a] / controller_.stroke_m[a];
      s.position[a] = m.encoder[a];
      s.cost += (s.force[a] * scale) * (s.force[a] * scale);
    }
    s.external = push;
    if (m.stance.known) {
      s.bearing = m.stance.bearing;
      s.fallen = m.stance.fallen;
      s.cop = m.stance.cop;
      s.margin_m = m.stance.margin_m;
    }
    writer_.write(s, offset_, 2);
    sum_ = {};
    tilted_ = {};
    count_ = 0;
  }
  void finish() { writer_.finish(); }

 private:
  TraceWriter writer_;
  double offset_;
  long steps_;
  ControllerConfig controller_;
  std::array<double, 6> sum_{};
  std::array<double, 3> tilted_{};  // tilted_weight's sum: the forces less the weight, as the controller's
  int count_ = 0;
};

// A controller on a fresh torso under `schedule` for `seconds`, lockstep at the sensor rate.
// With `curve`, also the RMS per learning-curve window from `curve_from` on, the windows closed
// as the experiment closes the learned controller's.
template <typename Controller>
ForceFigures run_reference(const ExperimentConfig& c, const TorsoConfig& torso,
                           const PushScheduleConfig& schedule, double seconds, Controller&& controller,
                           ForceAccumulator* curve = nullptr, double curve_from = 0.0,
                           PeriodTrace* trace = nullptr) {
  const std::unique_ptr<SimulatedPlant> robot =
      make_plant(PlantConfig{torso, c.legs});  // the torso, or on its legs
  SimulatedPlant& plant = *robot;
  PushSchedule pushes(schedule);
  ForceAccumulator stats;
  stats.weight = c.torso.total_mass() * c.torso.gravity;
  stats.pushes = &pushes.pushes();
  if (curve) curve->weight = stats.weight;
  double next_window = curve_from + c.learning_curve_window_s;
  const long ticks = std::lround(seconds / c.torso.step_s);
  for (long k = 0; k < ticks; ++k) {
    const Measurement m = plant.measure();
    const std::array<double, 3> push = pushes.force_at(m.time);
    plant.set_external_force({ExternalForce::Body::kTrunk, push});
    stats.add(m);
    if (curve && m.time >= curve_from - 1e-9) {
      curve->add(m);
      if (m.time >= next_window - 1e-9) {
        curve->close_window(m.time - curve_from);
        next_window += c.learning_curve_window_s;
      }
    }
    const Command command = controller.command(m);
    if (trace) trace->add(k, m, command, push);
    plant.advance(command);
  }
  if (curve) curve->close_window(plant.measure().time - curve_from);
  if (trace) trace->finish();
  return stats.figures();
}

// On the steering schedule; traced when `trace` is not empty.
template <typename Controller>
ForceFigures run_reference(const ExperimentConfig& c, const TorsoConfig& torso, Controller&& controller,
                           const std::filesystem::path& trace = {}, double trace_offset_s = 0.0) {
  std::optional<PeriodTrace> rows;
  if (!trace.empty()) rows.emplace(trace, c, trace_offset_s);
  return run_reference(c, torso, steering_schedule(c), c.steer_s, std::forward<Controller>(controller),
                       nullptr, 0.0, rows ? &*rows : nullptr);
}

}  // namespace

std::filesystem::path reference_trace_path(const std::filesystem::path& dir, std::string_view name) {
  return dir / cat("reference-", name, ".csv");
}

ForceFigures run_on_steering(const ExperimentConfig& c, const TorsoConfig& torso,
                             const std::function<Command(const Measurement&)>& controller,
                             const std::filesystem::path& trace, double trace_offset_s) {
  struct Wrapped {
    const std::function<Command(const Measurement&)>& f;
    Command command(const Measurement& m) const { return f(m); }
  };
  return run_reference(c, torso, Wrapped{controller}, trace, trace_offset_s);
}

PushScheduleConfig learning_schedule(const ExperimentConfig& c) {
  PushScheduleConfig s = c.pushes;
  s.length_s = c.stand_s + c.learn_s;  // the schedule's clock starts with the stand
  return s;
}

PushScheduleConfig steering_schedule(const ExperimentConfig& c) {
  PushScheduleConfig s = c.steer_pushes.value_or(c.pushes);
  s.seed = c.pushes.seed + 1;  // a fresh schedule (of the same kind, without steer_pushes)
  s.start_s = c.steer_quiet_s;
  s.length_s = c.steer_s;
  return s;
}

References run_references(const ExperimentConfig& c, ReferenceRuns runs) {
  References out;
  const double t0 = monotonic_s();
  const TorsoConfig torso = experiment_torso(c);
  const PushScheduleConfig learning = learning_schedule(c);
  ReflexOptions reflex_options = c.reflex;
  reflex_options.period_s = c.schedule.propagation_period_s();
  out.reflex_design =
      design_reflex(torso, PushSchedule(learning).pushes(), learning.length_s, reflex_options);
  out.design_wall_s = monotonic_s() - t0;
  const std::vector<Push> steering = PushSchedule(steering_schedule(c)).pushes();
  OracleController oracle(torso, steering);
  out.oracle_certified = true;
  for (const auto& plans : oracle.plans())
    for (const auto& plan : plans) out.oracle_certified = out.oracle_certified && plan.certified();
  auto trace = [&](std::string_view name) {
    return runs.trace_dir.empty() ? std::filesystem::path() : reference_trace_path(runs.trace_dir, name);
  };
  const double offset = runs.trace_offset_s;
  if (runs.none) out.none = run_reference(c, torso, NeutralController{}, trace("none"), offset);
  out.reflex = run_reference(c, torso, ReflexController(torso, out.reflex_design), trace("reflex"), offset);
  // The oracle streams to the position loops at the sensor rate: the boards hold each of its
  // targets for one step, whatever their command path.
  TorsoConfig streamed = torso;
  streamed.command_path = CommandPath::kHold;
  out.oracle = run_reference(c, streamed, oracle, trace("oracle"), offset);
  if (runs.onset_oracle)
    out.onset_oracle = run_reference(c, streamed, OracleController(torso, steering, 0.0));
  if (runs.reflex_long) {
    PushScheduleConfig long_schedule = learning;
    long_schedule.seed = c.pushes.seed + kLongReflexSeed;
    long_schedule.length_s = kLongReflexFactor * learning.length_s;
    const ReflexDesign design =
        design_reflex(torso, PushSchedule(long_schedule).pushes(), long_schedule.length_s, reflex_options);
    out.reflex_long = run_reference(c, torso, ReflexController(torso, design));
  }
  if (runs.learning_curves) {
    // The learning stage as the learned controller lives it: the stand, then the stage, on one
    // torso; the windows from the stage's start.
    const double length = c.stand_s + c.learn_s;
    ForceAccumulator none, reflex, oracle_curve;
    run_reference(c, torso, learning, length, NeutralController{}, &none, c.stand_s);
    run_reference(c, torso, learning, length, ReflexController(torso, out.reflex_design), &reflex, c.stand_s);
    run_reference(c, streamed, learning, length, OracleController(torso, PushSchedule(learning).pushes()),
                  &oracle_curve, c.stand_s);
    ReferenceCurves curves;
    curves.t = none.curve_t;
    curves.none = none.curve;
    curves.reflex = reflex.curve;
    curves.oracle = oracle_curve.curve;
    out.learning_curves = std::move(curves);
  }
  out.wall_s = monotonic_s() - t0;
  return out;
}

PlantConfig experiment_plant(const ExperimentConfig& c) { return PlantConfig{experiment_torso(c), c.legs}; }

TorsoConfig experiment_torso(const ExperimentConfig& c) {
  TorsoConfig t = c.torso;
  t.sensor.seed = c.seed;
  // The boards take one target per propagation period: the controller's stream sets their
  // command period (the torso file's period_s serves robian-board on its own).
  t.command_period_s = c.schedule.propagation_period_s();
  return t;
}

}  // namespace robian
