#include "engine/runtime/references.h"

#include <cmath>

#include "engine/monotonic_clock.h"
#include "engine/runtime/force_stats.h"
#include "plant/ode_torso.h"
#include "plant/reference_controllers.h"

namespace robian {

namespace {

template <typename Controller>
ForceFigures run_reference(const ExperimentConfig& c, const TorsoConfig& torso, Controller&& controller) {
  OdeTorso plant(torso);
  PushSchedule pushes(steering_schedule(c));
  ForceAccumulator stats;
  stats.weight = c.torso.total_mass() * c.torso.gravity;
  const long ticks = std::lround(c.steer_s / c.torso.step_s);
  for (long k = 0; k < ticks; ++k) {
    const Measurement m = plant.measure();
    plant.set_external_force({ExternalForce::Body::kTrunk, pushes.force_at(m.time)});
    stats.add(m);
    plant.advance(controller.command(m));
  }
  return stats.figures();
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
