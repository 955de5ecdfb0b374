#include "reference/reference_controllers.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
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

// With limits far away, only the two end conditions bind (sum a_k = 0 for the velocity,
// sum (n - k - 1/2) a_k = 0 for the position), and the optimum is the projection of p/m onto their
// null space: an independent closed form for the solver to match.
TEST(OraclePlanner, MatchesTheClosedFormWhenOnlyTheEndConditionsBind) {
  const int n = 130;
  std::vector<double> push(n, 0.0);
  for (int k = 30; k < 55; ++k) push[k] = 12.0;  // 12 N for 0.25 s after 0.3 s of lead
  const double mass = 2.0, h = 0.01;
  ActuatorConfig wide;
  wide.stroke_m = 10.0;
  wide.max_speed_mps = 100.0;
  wide.max_force_N = 1e4;
  const OraclePlan plan = plan_episode(mass, 0.0, wide, 0.0, push);
  EXPECT_TRUE(plan.certified());

  Eigen::MatrixXd ends(2, n);
  for (int k = 0; k < n; ++k) ends(0, k) = 1.0, ends(1, k) = n - k - 0.5;
  const Eigen::VectorXd free = Eigen::Map<const Eigen::VectorXd>(push.data(), n) / mass;
  const Eigen::VectorXd a = free - ends.transpose() * (ends * ends.transpose()).ldlt().solve(ends * free);
  const double expected = h * (mass * a - Eigen::Map<const Eigen::VectorXd>(push.data(), n)).squaredNorm();
  EXPECT_NEAR(plan.cost, expected, 1e-9 * expected);
  EXPECT_NEAR(plan.x.back(), 0.0, 1e-12);
  EXPECT_NEAR(plan.v.back(), 0.0, 1e-12);
  // Spreading the 3 N s impulse over the 1.3 s episode (and bringing the mass back) leaves
  // about a quarter of the push's own J (measured 0.26).
  EXPECT_LT(plan.cost, 0.3 * h * 25 * 144.0);
}

TEST(OraclePlanner, RespectsEveryLimitAndCertifiesItsOptimum) {
  std::vector<double> push(160, 0.0);
  for (int k = 30; k < 60; ++k) push[k] = -20.0;  // a strong 0.3 s pull: the stroke binds
  TorsoConfig torso;
  const OraclePlan plan = plan_episode(torso.mass[0], 0.0, torso.actuator[0], 1.0, push);
  EXPECT_TRUE(plan.certified()) << plan.cost << " vs bound " << plan.lower_bound;
  EXPECT_TRUE(plan.polished);
  double largest_stroke = 0.0, fastest = 0.0;
  for (double x : plan.x) largest_stroke = std::max(largest_stroke, std::abs(x));
  for (double v : plan.v) fastest = std::max(fastest, std::abs(v));
  EXPECT_LE(largest_stroke, torso.actuator[0].stroke_m + 1e-9);
  EXPECT_NEAR(largest_stroke, torso.actuator[0].stroke_m, 1e-9);  // it uses the whole stroke
  EXPECT_LE(fastest, torso.actuator[0].max_speed_mps + 1e-9);
  // The bound is a bound: neutral (a = 0, cost sum p^2 h) cannot beat it.
  double neutral = 0.0;
  for (double p : push) neutral += p * p * plan.h;
  EXPECT_LE(plan.lower_bound, neutral);
  EXPECT_LT(plan.cost, neutral);
}

TEST(OracleController, SpreadsThePushesWithinTheActuatorLimits) {
  TorsoConfig config;
  config.sensor.force_noise_N = 0.0;
  PushScheduleConfig pc;
  pc.start_s = 1.0;
  pc.length_s = 30.0;
  pc.phases = {PushPhase{Axis::kX, 4, {6, 20}, {0.1, 0.4}, {0.6, 2.0}, 0.5},
               PushPhase{Axis::kZ, 4, {6, 20}, {0.1, 0.4}, {0.6, 2.0}, 0.5},
               PushPhase{Axis::kY, 2, {4, 15}, {0.1, 0.3}, {0.6, 2.0}, 0.5}};
  const PushSchedule schedule(pc);
  const OracleController oracle(config, schedule.pushes());
  int plans = 0;
  for (const auto& axis_plans : oracle.plans())
    for (const auto& plan : axis_plans) {
      EXPECT_TRUE(plan.certified()) << "plan at " << plan.start_s << " s: cost " << plan.cost << ", bound "
                                    << plan.lower_bound << ", violation " << plan.primal_residual;
      ++plans;
    }
  EXPECT_GE(plans, 8);

  const Outcome none = simulate(config, schedule, pc.length_s, NeutralController{});
  const Outcome best = simulate(config, schedule, pc.length_s, oracle);
  std::printf("RMS force, none vs oracle: X %.2f vs %.2f N, Y %.2f vs %.2f N, Z %.2f vs %.2f N\n",
              none.rms[0], best.rms[0], none.rms[1], best.rms[1], none.rms[2], best.rms[2]);
  // Measured: 0.61 (X), 0.45 (Y), 0.60 (Z) of the RMS without control.
  for (int a = 0; a < 3; ++a) EXPECT_LT(best.rms[a], 0.7 * none.rms[a]) << "axis " << a;
  EXPECT_LE(best.fastest, config.actuator[0].max_speed_mps * (1 + 1e-6));
}

TEST(NeutralController, HoldsTheMassesAtNeutral) {
  EXPECT_EQ(NeutralController{}.command(Measurement{}).target, (std::array<double, 3>{0, 0, 0}));
}

}  // namespace
}  // namespace robian
