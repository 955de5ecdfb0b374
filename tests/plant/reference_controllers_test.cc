#include "plant/reference_controllers.h"

#include <gtest/gtest.h>

#include <cmath>

#include "plant/ode_torso.h"

namespace robian {
namespace {

struct Outcome {
  std::array<double, 3> rms{};  // of F_X, F_Y - weight, F_Z
  bool hit_stroke = false;
  double fastest = 0.0;
};

template <typename Controller>
Outcome simulate(const TorsoConfig& config, PushSchedule schedule, double seconds,
                 const Controller& controller) {
  OdeTorso torso(config);
  Outcome run;
  const int steps = static_cast<int>(seconds / config.step_s);
  const double weight = config.total_mass() * config.gravity;
  for (int k = 0; k < steps; ++k) {
    const Measurement m = torso.measure();
    torso.set_external_force({ExternalForce::Body::kTrunk, schedule.force_at(m.time)});
    torso.advance(controller.command(m));
    const Wrench& w = torso.exact_wrench();
    run.rms[0] += w.force[0] * w.force[0];
    run.rms[1] += (w.force[1] - weight) * (w.force[1] - weight);
    run.rms[2] += w.force[2] * w.force[2];
    run.hit_stroke = run.hit_stroke || (torso.measure().status & kStatusStrokeLimit);
    for (int a = 0; a < 3; ++a) run.fastest = std::max(run.fastest, std::abs(torso.after(2 + a).velocity[a]));
  }
  for (double& r : run.rms) r = std::sqrt(r / steps);
  return run;
}

TEST(OracleController, CancelsMostOfThePushesWithinTheActuatorLimits) {
  TorsoConfig config;
  config.sensor.force_noise_N = 0.0;
  PushScheduleConfig pc;
  pc.start_s = 1.0;
  pc.length_s = 30.0;
  pc.phases = {PushPhase{Axis::kX, 4, {8, 30}, {0.2, 0.8}, {0.6, 2.0}, 0.5},
               PushPhase{Axis::kZ, 4, {8, 30}, {0.2, 0.8}, {0.6, 2.0}, 0.5},
               PushPhase{Axis::kY, 2, {5, 20}, {0.2, 0.6}, {0.6, 2.0}, 0.5}};
  const PushSchedule schedule(pc);
  const OracleController oracle(config, schedule.pushes());
  for (const auto& plans : oracle.plans())
    for (const auto& plan : plans) EXPECT_LT(plan.primal_residual, 1e-3);  // measured: up to 2.8e-4

  const Outcome none = simulate(config, schedule, pc.length_s, NeutralController{});
  const Outcome best = simulate(config, schedule, pc.length_s, oracle);
  std::printf("RMS force, none vs oracle: X %.2f vs %.2f N, Y %.2f vs %.2f N, Z %.2f vs %.2f N\n",
              none.rms[0], best.rms[0], none.rms[1], best.rms[1], none.rms[2], best.rms[2]);
  // Measured: 0.83 (X), 0.62 (Y), 0.83 (Z) of the RMS without control. The masses' strokes
  // and speeds bound the impulse they can absorb (2 kg x 0.6 m/s on X against pushes of up
  // to 30 N x 0.8 s), so even the oracle removes only part of long pushes.
  for (int a = 0; a < 3; ++a) EXPECT_LT(best.rms[a], 0.9 * none.rms[a]) << "axis " << a;
  EXPECT_LE(best.fastest, 0.6 * (1 + 1e-6));
}

TEST(NeutralController, HoldsTheMassesAtNeutral) {
  EXPECT_EQ(NeutralController{}.command(Measurement{}).target, (std::array<double, 3>{0, 0, 0}));
}

}  // namespace
}  // namespace robian
