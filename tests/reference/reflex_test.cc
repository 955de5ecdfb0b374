// The boards' command paths, the linearised loop, and the reflex reference's programme and
// certificate (plant/client_board.h, plant/linear_loop.h, reference/reflex.h).
#include "reference/reflex.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "plant/ode_torso.h"
#include "reference/reference_controllers.h"

namespace robian {
namespace {

const std::string kResources = ROBIAN_RESOURCES;

TorsoConfig default_torso() {
  TorsoConfig t = load_torso_config(kResources + "/plant/robian-torso.json");
  t.sensor.force_noise_N = t.sensor.moment_noise_Nm = 0.0;
  return t;
}

// A short schedule of pushes on X and Z (and one on Y) from the default push file's kind.
std::vector<Push> short_schedule(double length_s, std::uint64_t seed = 5) {
  PushScheduleConfig c = load_push_schedule(kResources + "/pushes/paper-learning.json");
  c.seed = seed;
  c.start_s = 1.0;
  c.length_s = length_s;
  c.phases[0].count = c.phases[1].count = 3;
  return PushSchedule(c).pushes();
}

// -- the linearised loop is the ODE torso's axis for small motions ----------------------------

class LinearLoopMatchesOde : public testing::TestWithParam<CommandPath> {};

TEST_P(LinearLoopMatchesOde, ForceAndPositionOverTwoSeconds) {
  TorsoConfig torso = default_torso();
  torso.command_path = GetParam();
  OdeTorso ode(torso);
  std::array<LinearAxisLoop, 3> model{LinearAxisLoop(torso, 0), LinearAxisLoop(torso, 1),
                                      LinearAxisLoop(torso, 2)};
  std::mt19937_64 rng(3);
  // Targets within 0.5 mm each period: far from every limit on every path (the spline turns
  // the targets' second difference into an acceleration: 2 mm / T^2 is 20 m/s^2).
  std::uniform_real_distribution<double> small(-0.0005, 0.0005);
  const double weight = torso.total_mass() * torso.gravity;
  Command c;
  double worst_force = 0.0, worst_position = 0.0, scale = 0.0;
  for (int n = 0; n < 2000; ++n) {
    if (n % 10 == 0)
      for (double& t : c.target) t = small(rng);
    const std::array<double, 3> push{3.0 * std::sin(0.01 * n), 0.0,
                                     -2.0};  // F = m a - P holds with pushes too
    ode.set_external_force({ExternalForce::Body::kTrunk, push});
    ode.advance(c);
    for (int a = 0; a < 3; ++a) {
      const double ma = model[a].step(c.target[a]);
      const double sensor = ode.exact_wrench().force[a] - (a == 1 ? weight : 0.0);
      worst_force = std::max(worst_force, std::abs(sensor - (ma - push[a])));
      worst_position = std::max(worst_position, std::abs(ode.mass_positions()[a] - model[a].position()));
      scale = std::max(scale, std::abs(ma));
    }
  }
  EXPECT_GT(scale,
            0.5);  // the masses did move
                   // ODE solves the welded sensor mount to about 2e-6 of the load it carries (the trunk's
  // weight, measured): 1e-5 of it here.
  EXPECT_LT(worst_force, 1e-5 * weight);
  EXPECT_LT(worst_position, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(EveryPath, LinearLoopMatchesOde,
                         testing::Values(CommandPath::kHold, CommandPath::kInterpolate, CommandPath::kSpline),
                         [](const auto& param_info) { return std::string(to_string(param_info.param)); });

// The push estimate's model, shared by the reflex and the balance controller: on the ODE torso
// pushed, a period's mean force less the model's mean m a is minus the period's mean push.
TEST(PushModel, TheMeanForceLessTheModelsIsMinusTheMeanPush) {
  TorsoConfig torso = default_torso();
  OdeTorso ode(torso);
  PushModel model(
      {LinearAxisLoop(torso, 0, true), LinearAxisLoop(torso, 1, true), LinearAxisLoop(torso, 2, true)});
  const double weight = torso.total_mass() * torso.gravity;
  std::array<double, 3> force_sum{}, push_sum{};
  double worst = 0.0, largest_push = 0.0;
  Command c;
  for (int n = 1; n <= 3000; ++n) {
    const double t = n * torso.step_s;
    const std::array<double, 3> push{20.0 * std::sin(2.0 * t), 5.0 * std::cos(t), -12.0 * std::sin(3.0 * t)};
    ode.set_external_force({ExternalForce::Body::kTrunk, push});
    ode.advance(c);
    model.step(c.target, false);
    const Measurement m = ode.measure();
    for (int a = 0; a < 3; ++a) {
      force_sum[a] += m.wrench.force[a] - (a == 1 ? weight : 0.0);
      push_sum[a] += push[a];
    }
    if (n % 10 == 0) {  // a period: its estimate, and a new target
      ASSERT_EQ(model.steps(), 10);
      for (int a = 0; a < 3; ++a) {
        const double estimate = force_sum[a] / 10 - model.sum()[a] / model.steps();
        worst = std::max(worst, std::abs(estimate + push_sum[a] / 10));
        largest_push = std::max(largest_push, std::abs(push_sum[a] / 10));
      }
      force_sum = push_sum = {};
      model.clear();
      c.target = {0.04 * std::sin(5.0 * t), 0.01 * std::sin(3.0 * t), 0.04 * std::cos(4.0 * t) - 0.04};
    }
  }
  EXPECT_GT(largest_push, 15.0);
  EXPECT_LT(worst, 1e-3) << "N";
  // reset_loops() puts the loops at rest and keeps the sum; clear() empties it.
  model.step(c.target, false);
  const std::array<double, 3> kept = model.sum();
  model.reset_loops();
  EXPECT_EQ(model.sum(), kept);
  EXPECT_EQ(model.steps(), 1);
  model.clear();
  EXPECT_EQ(model.sum(), (std::array<double, 3>{}));
  EXPECT_EQ(model.steps(), 0);
}

// -- the command paths do what docs/plant.md says ---------------------------------------------

// The reference each path makes of one target step, read through a board with no loop error.
TEST(CommandPath, InterpolateAndSplineSpreadATargetStepOverThePeriod) {
  TorsoConfig t = default_torso();
  const double m = t.mass[0];
  for (CommandPath path : {CommandPath::kInterpolate, CommandPath::kSpline}) {
    t.command_path = path;
    ClientBoard board(t, 0);
    // x = v = 0: the force is m (a_ff + w^2 r + 2 zeta w v_ff), so forces tell the reference.
    std::vector<double> forces;
    for (int n = 0; n < 40; ++n) forces.push_back(board.force(n < 10 ? 0.0 : 0.01, 0.0, 0.0) / m);
    for (int n = 0; n < 10; ++n) EXPECT_EQ(forces[n], 0.0) << to_string(path);
    // The first step of the new target: no position change yet, but velocity (and for the
    // spline acceleration) fed forward: never the hold path's w^2 * 1 cm jump alone.
    const double w = t.actuator[0].omega(), zeta = t.actuator[0].damping;
    if (path == CommandPath::kInterpolate) {
      EXPECT_NEAR(forces[10], 2 * zeta * w * 0.01 / 0.01, 1e-9);
    } else {
      EXPECT_NEAR(forces[10], 0.01 / (0.01 * 0.01), 1e-9);  // a_ff = second difference / T^2
    }
  }
  // Hold: the step at once.
  t.command_path = CommandPath::kHold;
  ClientBoard hold(t, 0);
  EXPECT_NEAR(hold.force(0.01, 0.0, 0.0) / m, std::pow(t.actuator[0].omega(), 2) * 0.01, 1e-9);
}

TEST(CommandPath, ASplineFollowsTheTargetsMidpointsWithContinuousVelocity) {
  TorsoConfig t = default_torso();
  t.command_path = CommandPath::kSpline;
  LinearAxisLoop loop(t, 0);
  // A ramp of targets: the spline runs 1.5 periods behind it, at its speed, with no jolt.
  double last_v = 0.0, worst_dv = 0.0;
  for (int n = 0; n < 600; ++n) {
    const double target = 0.0005 * (n / 10);  // 5 cm/s in steps of one period
    loop.step(target);
    worst_dv = std::max(worst_dv, std::abs(loop.velocity() - last_v));
    last_v = loop.velocity();
  }
  EXPECT_NEAR(loop.velocity(), 0.05, 1e-6);
  EXPECT_LT(worst_dv, 0.0051);  // at most the ramp speed spread over a period: 5 m/s^2 for 1 ms
}

// -- the programme and its certificate --------------------------------------------------------

TEST(Reflex, TheDesignIsCertifiedAndNoFeasibleFilterOfItsClassDoesBetter) {
  TorsoConfig torso = default_torso();
  torso.actuator[0].stroke_m = torso.actuator[2].stroke_m = 0.05;  // so that the limits bind
  const std::vector<Push> pushes = short_schedule(30.0);
  ReflexOptions o;
  const ReflexDesign d = design_reflex(torso, pushes, 30.0, o);
  ASSERT_TRUE(d.certified());
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  for (int axis : {0, 2}) {
    const ReflexCertificate& c = d.certificate[axis];
    EXPECT_LE(c.lower_bound, c.cost + 1e-9 * c.cost);
    EXPECT_LT(c.cost, 0.9 * c.none_cost);  // it does remove force
    EXPECT_GT(c.rows, 0);                  // and the limits bind: the programme is not a plain least squares
    // The evaluation of the same filter agrees with the design's own cost.
    const ReflexEvaluation e = evaluate_reflex_filter(torso, pushes, 30.0, o, axis, d.taps[axis]);
    EXPECT_NEAR(e.cost, c.cost, 1e-6 * c.cost);
    EXPECT_LE(e.max_excess, 1e-9);
    // Random feasible filters near the optimum, and far from it, never cost less.
    int feasible = 0;
    for (int trial = 0; trial < 60; ++trial) {
      std::vector<double> q = d.taps[axis];
      const double size = trial < 30 ? 1e-3 : 0.1;
      double norm = 0.0;
      for (double v : q) norm = std::max(norm, std::abs(v));
      for (double& v : q) v += size * norm * normal(rng) / std::sqrt(static_cast<double>(q.size()));
      const ReflexEvaluation p = evaluate_reflex_filter(torso, pushes, 30.0, o, axis, q);
      if (p.max_excess > 0) continue;
      ++feasible;
      EXPECT_GE(p.cost, c.lower_bound) << "trial " << trial;
    }
    EXPECT_GT(feasible, 5) << "too few feasible perturbations to say anything";
  }
}

// With the limits out of reach, the programme is a least-squares fit: check it against the
// regression written out directly, tap by tap, from the linear loop.
TEST(Reflex, MatchesTheDirectLeastSquaresFitWhenNoLimitBinds) {
  TorsoConfig torso = default_torso();
  for (auto& a : torso.actuator) a.stroke_m = 1.0, a.max_speed_mps = 10.0, a.max_force_N = 1e4;
  const std::vector<Push> pushes = short_schedule(12.0, 2);
  ReflexOptions o;
  o.memory_s = 0.2;
  o.impulse_levels_Ns = {0.5};
  o.admittances.clear();
  const ReflexDesign d = design_reflex(torso, pushes, 12.0, o);
  ASSERT_TRUE(d.certificate[0].certified());
  EXPECT_EQ(d.certificate[0].rows, 0);

  const int T = 12000, N = 10, L = 20, K = T / N, W = 50;
  std::vector<double> push(T, 0.0), dk(K, 0.0), impulse(K, 0.0);
  for (int n = 0; n < T; ++n)
    for (const Push& p : pushes)
      if (p.axis == Axis::kX) push[n] += p.force_at(n * 0.001);
  for (int k = 1; k < K; ++k) {
    for (int s = 0; s < N; ++s) dk[k] -= push[(k - 1) * N + s] / N;
  }
  for (int k = 0; k < K; ++k)
    for (int j = 0; j < W && j <= k; ++j) impulse[k] += 0.01 * dk[k - j];
  Eigen::MatrixXd B(T, 2 * L);
  for (int f = 0; f < 2; ++f)
    for (int j = 0; j < L; ++j) {
      LinearAxisLoop loop(torso, 0);
      for (int n = 0; n < T; ++n) {
        const int k = n / N - j;
        const double u = k < 0 ? 0.0 : f == 0 ? dk[k] : std::clamp(impulse[k], -0.5, 0.5);
        B(n, f * L + j) = loop.step(u);
      }
    }
  const Eigen::VectorXd q =
      (B.transpose() * B).ldlt().solve(B.transpose() * Eigen::Map<const Eigen::VectorXd>(push.data(), T));
  for (int v = 0; v < 2 * L; ++v)
    EXPECT_NEAR(d.taps[0][v], q[v], 1e-6 * q.cwiseAbs().maxCoeff()) << "tap " << v;
}

// More speed or more stroke enlarges the feasible set: the certified optima can only improve
// (the closed-loop figures on another schedule need not, and are measured by the room study).
TEST(Reflex, MoreSpeedOrStrokeNeverGivesLessRoom) {
  const std::vector<Push> pushes = short_schedule(30.0);
  auto cost = [&](double stroke, double speed) {
    TorsoConfig torso = default_torso();
    torso.actuator[0].stroke_m = stroke;
    torso.actuator[0].max_speed_mps = speed;
    const ReflexDesign d = design_reflex(torso, pushes, 30.0, ReflexOptions{});
    EXPECT_TRUE(d.certificate[0].certified()) << stroke << " m, " << speed << " m/s";
    double oracle = 0.0;
    const OracleController planned(torso, pushes);
    for (const auto& plan : planned.plans()[0]) oracle += plan.cost;
    return std::pair{d.certificate[0].cost, oracle};
  };
  double last_reflex = INFINITY, last_oracle = INFINITY;
  for (double stroke : {0.05, 0.08, 0.12, 0.16}) {
    const auto [reflex, oracle] = cost(stroke, 2.0);
    EXPECT_LE(reflex, last_reflex * (1 + 1e-6)) << "stroke " << stroke;
    EXPECT_LE(oracle, last_oracle * (1 + 1e-6)) << "stroke " << stroke;
    last_reflex = reflex, last_oracle = oracle;
  }
  last_reflex = last_oracle = INFINITY;
  for (double speed : {0.4, 0.8, 1.4, 2.0}) {
    const auto [reflex, oracle] = cost(0.12, speed);
    EXPECT_LE(reflex, last_reflex * (1 + 1e-6)) << "speed " << speed;
    EXPECT_LE(oracle, last_oracle * (1 + 1e-6)) << "speed " << speed;
    last_reflex = reflex, last_oracle = oracle;
  }
}

TEST(Reflex, OnTheOdeTorsoTheControllerReproducesTheDesignedCost) {
  // Closed loop on the ODE torso over the design's own schedule: what the programme predicted.
  const TorsoConfig torso = default_torso();
  const std::vector<Push> pushes = short_schedule(20.0);
  const ReflexDesign d = design_reflex(torso, pushes, 20.0, ReflexOptions{});
  ReflexController reflex(torso, d);
  OdeTorso ode(torso);
  double cost = 0.0;
  for (int n = 0; n < 20000; ++n) {
    const Measurement m = ode.measure();
    std::array<double, 3> f{};
    for (const Push& p : pushes) f[static_cast<int>(p.axis)] += p.force_at(m.time);
    ode.set_external_force({ExternalForce::Body::kTrunk, f});
    ode.advance(reflex.command(m));
    const double fx = ode.exact_wrench().force[0];
    cost += 0.001 * fx * fx;
  }
  EXPECT_NEAR(cost, d.certificate[0].cost, 1e-3 * d.certificate[0].cost);
}

// A target that misses the board's tick (TorsoConfig::command_late_probability) is no push: the
// estimator's model steps with the targets the torso says its boards applied. Without them (a plant
// that does not say) the same missed ticks read as pushes of several newtons.
TEST(PushEstimator, ATargetThatMissedItsTickIsNotReadAsAPush) {
  for (bool extrapolate : {false, true}) {
    TorsoConfig torso = default_torso();
    torso.command_late_probability = 0.2;
    torso.extrapolate_missed_ticks = extrapolate;  // the model is told of the missed ticks too
    const int steps = 10;
    torso.command_period_s = steps * torso.step_s;
    auto worst_estimate = [&](bool applied_known) {
      OdeTorso ode(torso);
      PushEstimator estimator(torso, steps);
      double worst = 0.0;
      Command c;
      for (int n = 0; n < 3000; ++n) {
        Measurement m = ode.measure();
        m.applied_known = m.applied_known && applied_known;
        if (!applied_known) m.status &= ~kStatusTickMissed;  // told nothing of what the boards did
        std::array<double, 3> d{};
        if (estimator.observe(m, d)) {
          for (int a = 0; a < 3; ++a) worst = std::max(worst, std::abs(d[a]));
          const double t = n * torso.step_s;  // a new target every period, the masses moving
          c.target = {0.03 * std::sin(5.0 * t), 0.01 * std::sin(3.0 * t), 0.03 * std::cos(4.0 * t) - 0.03};
        }
        estimator.sent(c);
        ode.advance(c);
      }
      EXPECT_GT(ode.late_commands(), 30u);
      return worst;
    };
    const double with = worst_estimate(true), without = worst_estimate(false);
    EXPECT_LT(with, 1e-3) << "N: the model's error on the ODE torso, no push; extrapolate " << extrapolate;
    // (Measured: 55.7 N holding, 5.9 N extrapolating, whose line the untold model does not follow.)
    EXPECT_GT(without, extrapolate ? 2.0 : 10.0)
        << "N: the missed ticks read as pushes; extrapolate " << extrapolate;
  }
}

// The reflex's estimate takes the trunk's weight off along the sensor's vertical (force_less_weight):
// a trunk at rest on a sensor tilted by 0.2 rad reads no push, where F_Y less the weight alone
// would read W sin(0.2) = 25 N on Z.
TEST(PushEstimator, ATiltedSensorAtRestReadsNoPush) {
  const TorsoConfig torso = default_torso();
  const double weight = torso.total_mass() * torso.gravity;
  PushEstimator estimator(torso, 10);
  Measurement m;
  m.up = {0.0, std::cos(0.2), std::sin(0.2)};
  for (int a = 0; a < 3; ++a) m.wrench.force[a] = weight * m.up[a];
  int periods = 0;
  for (int n = 0; n < 100; ++n) {
    m.time = n * torso.step_s;
    std::array<double, 3> d{};
    if (estimator.observe(m, d)) {
      ++periods;
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(d[a], 0.0, 1e-9) << "axis " << a << ", step " << n;
    }
    estimator.sent(Command{});
  }
  EXPECT_EQ(periods, 10);
}

// A board that continues its line at a tick that found no new target spares the sensor the stop and
// the double step after it: the masses ramping at 0.2 m/s, one tick missed.
TEST(CommandPath, ExtrapolatingAMissedTickSparesTheSensorItsSpike) {
  auto worst_force = [](bool extrapolate, bool miss) {
    TorsoConfig torso = default_torso();
    torso.extrapolate_missed_ticks = extrapolate;
    OdeTorso ode(torso);
    double worst = 0.0;
    Command c;
    for (int n = 0; n < 600; ++n) {
      if (n % 10 == 0) c.target = {0.002 * (n / 10), 0.0, 0.0};  // 2 mm per 10 ms
      if (miss && n == 300) ode.miss_next_tick();                // the tick at n = 300 finds none new
      ode.advance(miss && n >= 300 && n < 310 ? Command{{0.002 * 29, 0.0, 0.0}} : c);
      if (n >= 250) worst = std::max(worst, std::abs(ode.exact_wrench().force[0]));
      if (miss && n == 300) {
        EXPECT_TRUE(ode.measure().status & kStatusTickMissed);
      } else {
        EXPECT_FALSE(ode.measure().status & kStatusTickMissed) << n;
      }
    }
    return worst;
  };
  const double steady = worst_force(false, false), held = worst_force(false, true),
               extrapolated = worst_force(true, true);
  EXPECT_GT(held, steady + 20.0);  // the stop and the double step: tens of newtons
  EXPECT_LT(extrapolated - steady, 0.1 * (held - steady));
}

// A client gone silent: the line goes on one period, then stops where it is, however many ticks
// follow without a target.
TEST(CommandPath, AnExtrapolatingBoardGoesOnOnePeriodAtMost) {
  TorsoConfig torso = default_torso();
  torso.extrapolate_missed_ticks = true;
  OdeTorso ode(torso);
  Command c;
  for (int n = 0; n < 300; ++n) {
    if (n % 10 == 0) c.target = {0.002 * (n / 10), 0.0, 0.0};  // 2 mm per 10 ms, up to 5.8 cm
    ode.advance(c);
  }
  for (int n = 300; n < 1300; ++n) {  // silence: every tick finds the last target again
    if (n % 10 == 0) ode.miss_next_tick();
    ode.advance(c);
  }
  EXPECT_NEAR(ode.mass_positions()[0], 0.058 + 0.002, 2e-4);  // one period's step beyond, at rest
}

// -- bad values --------------------------------------------------------------------------------

TEST(Reflex, BadOptionsAreRefusedWithTheFieldNamed) {
  const TorsoConfig torso = default_torso();
  const std::vector<Push> pushes = short_schedule(10.0);
  auto refused = [&](ReflexOptions o, const std::string& field) {
    try {
      design_reflex(torso, pushes, 10.0, o);
      ADD_FAILURE() << field << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  ReflexOptions o;
  o.memory_s = 0.0;
  refused(o, "memory_s");
  o = {};
  o.impulse_levels_Ns = {0.5, -1.0};
  refused(o, "impulse_levels_Ns");
  o = {};
  o.saturations_N = {std::nan("")};
  refused(o, "saturations_N");
  o = {};
  o.impulse_window_s = 0.0;
  refused(o, "impulse_window_s");
  o = {};
  o.limit_fraction = 1.5;
  refused(o, "limit_fraction");
  o = {};
  o.tail_s = -1.0;
  refused(o, "tail_s");
  o = {};
  o.tail_block_s = 0.0;
  refused(o, "tail_block_s");
  o = {};
  o.admittances = {Admittance{0.0, 1.0, 1.0}};
  refused(o, "admittances");
  o = {};
  o.period_s = 0.0105;
  refused(o, "period");
  EXPECT_THROW(design_reflex(torso, pushes, 0.0, ReflexOptions{}), std::invalid_argument);
  const ReflexDesign d = design_reflex(torso, pushes, 10.0, ReflexOptions{});
  EXPECT_THROW(evaluate_reflex_filter(torso, pushes, 10.0, ReflexOptions{}, 0, {1.0, 2.0}),
               std::invalid_argument);
  ReflexDesign wrong = d;
  wrong.taps[1].pop_back();
  EXPECT_THROW(ReflexController(torso, wrong), std::invalid_argument);
}

TEST(AdmittanceLaw, BadLawsAreRefused) {
  const TorsoConfig torso = default_torso();
  std::array<Admittance, 3> laws{};
  laws[2].mass_kg = 0.0;
  EXPECT_THROW(AdmittanceController(torso, 10, laws), std::invalid_argument);
  laws[2].mass_kg = 1.0;
  laws[0].damping_Ns_per_m = -1.0;
  EXPECT_THROW(AdmittanceController(torso, 10, laws), std::invalid_argument);
}

}  // namespace
}  // namespace robian
