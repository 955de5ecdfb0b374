#include "engine/runtime/references.h"

#include <cmath>
#include <utility>

#include "engine/base/monotonic_clock.h"
#include "engine/runtime/force_stats.h"
#include "plant/ode_torso.h"
#include "plant/reference/reference_controllers.h"

namespace robian {

namespace {

// A controller on a fresh torso under `schedule` for `seconds`, lockstep at the sensor rate.
// With `curve`, also the RMS per learning-curve window from `curve_from` on, the windows closed
// as the experiment closes the learned controller's.
template <typename Controller>
ForceFigures run_reference(const ExperimentConfig& c, const TorsoConfig& torso,
                           const PushScheduleConfig& schedule, double seconds, Controller&& controller,
                           ForceAccumulator* curve = nullptr, double curve_from = 0.0) {
  OdeTorso plant(torso);
  PushSchedule pushes(schedule);
  ForceAccumulator stats;
  stats.weight = c.torso.total_mass() * c.torso.gravity;
  if (curve) curve->weight = stats.weight;
  double next_window = curve_from + c.learning_curve_window_s;
  const long ticks = std::lround(seconds / c.torso.step_s);
  for (long k = 0; k < ticks; ++k) {
    const Measurement m = plant.measure();
    plant.set_external_force({ExternalForce::Body::kTrunk, pushes.force_at(m.time)});
    stats.add(m);
    if (curve && m.time >= curve_from - 1e-9) {
      curve->add(m);
      if (m.time >= next_window - 1e-9) {
        curve->close_window(m.time - curve_from);
        next_window += c.learning_curve_window_s;
      }
    }
    plant.advance(controller.command(m));
  }
  if (curve) curve->close_window(plant.measure().time - curve_from);
  return stats.figures();
}

template <typename Controller>
ForceFigures run_reference(const ExperimentConfig& c, const TorsoConfig& torso, Controller&& controller) {
  return run_reference(c, torso, steering_schedule(c), c.steer_s, std::forward<Controller>(controller));
}

}  // namespace

ForceFigures run_on_steering(const ExperimentConfig& c, const TorsoConfig& torso,
                             const std::function<Command(const Measurement&)>& controller) {
  struct Wrapped {
    const std::function<Command(const Measurement&)>& f;
    Command command(const Measurement& m) const { return f(m); }
  };
  return run_reference(c, torso, Wrapped{controller});
}

PushScheduleConfig learning_schedule(const ExperimentConfig& c) {
  PushScheduleConfig s = c.pushes;
  s.length_s = c.stand_s + c.learn_s;  // the schedule's clock starts with the stand
  return s;
}

PushScheduleConfig steering_schedule(const ExperimentConfig& c) {
  PushScheduleConfig s = c.pushes;
  s.seed = c.pushes.seed + 1;  // a fresh schedule of the same kind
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
  if (runs.none) out.none = run_reference(c, torso, NeutralController{});
  out.reflex = run_reference(c, torso, ReflexController(torso, out.reflex_design));
  // The oracle streams to the position loops at the sensor rate: the boards hold each of its
  // targets for one step, whatever their command path.
  TorsoConfig streamed = torso;
  streamed.command_path = CommandPath::kHold;
  out.oracle = run_reference(c, streamed, oracle);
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

TorsoConfig experiment_torso(const ExperimentConfig& c) {
  TorsoConfig t = c.torso;
  t.sensor.seed = c.seed;
  // The boards take one target per propagation period: the controller's stream sets their
  // command period (the torso file's period_s serves robian-board on its own).
  t.command_period_s = c.schedule.propagation_period_s();
  return t;
}

}  // namespace robian
