// The balance controller as a whole: a fall and the stand-up after it, the fall trip, and reset(),
// each against a controller made new.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "plant/ode_torso.h"
#include "runtime/balance_controller.h"
#include "runtime/experiment.h"
#include "runtime/references.h"
#include "runtime/schedulers.h"
#include "telemetry/lockfree.h"

namespace robian {
namespace {

// Periods [from, to) of measurements on a robot lying in [lying_from, lying_to) and otherwise
// pushed by a smooth force; each period's command.
std::vector<Command> drive_falling(BalanceController& controller, double h, int from, int to, int lying_from,
                                   int lying_to) {
  const ControllerConfig& k = controller.config();
  const int per = k.sensor_steps_per_propagation();
  std::vector<Command> out;
  for (int period = from; period < to; ++period) {
    const bool lying = period >= lying_from && period < lying_to;
    for (int i = 0; i < per; ++i) {
      Measurement m;
      m.time = (period * per + i) * h;
      m.wrench.force = {8.0 * std::sin(3.0 * m.time), k.weight_N + 2.0 * std::cos(5.0 * m.time),
                        lying ? -120.0 : 6.0 * std::sin(2.0 * m.time)};
      m.encoder = {0.002 * std::sin(4.0 * m.time), 0.0, -0.001};
      m.stance.known = true;
      m.stance.fallen = lying;
      m.stance.falls = period >= lying_from ? 1 : 0;
      controller.measure(m);
    }
    out.push_back(controller.propagate((period + 1) * per * h, {}));
  }
  return out;
}

// improved.json's controller in the closed-loop mode, its initial set and its periods: what the
// tests of this file drive.
struct Rig {
  ExperimentConfig c = load_experiment(ROBIAN_RESOURCES "/experiments/improved.json");
  ControllerConfig k = controller_config(c, ErrorMode::kClosedLoop);
  Parameters p = initial_parameters(k.spec, c.init, 5);
  int per = k.sensor_steps_per_propagation();
  double h = c.torso.step_s;
};

// A robot that falls: P holds the masses at neutral while it lies, and once it stands again steers
// as a fresh controller would (the network's state and the push estimate's model start afresh).
TEST(BalanceControllerFalls, LyingHoldsNeutralAndAStandUpStartsAfresh) {
  const Rig rig;
  BalanceController fell(rig.k, rig.p), fresh(rig.k, rig.p);
  fell.set_learning(false);
  fresh.set_learning(false);
  const std::vector<Command> before = drive_falling(fell, rig.h, 0, 200, 100, 150);
  for (int period = 100; period < 150; ++period)
    EXPECT_EQ(before[period].target, (std::array<double, 3>{})) << "lying, period " << period;
  EXPECT_NE(before[99].target, (std::array<double, 3>{}));
  EXPECT_EQ(fell.counters().fallen_steps.load(), 50u);
  EXPECT_EQ(fell.counters().stand_ups.load(), 1u);
  EXPECT_EQ(fell.counters().fall_trips.load(), 0u);  // (the fall trip is off in improved.json)
  const std::vector<Command> fresh_after = drive_falling(fresh, rig.h, 150, 200, 0, 0);
  for (int period = 150; period < 200; ++period)
    EXPECT_EQ(before[period].target, fresh_after[period - 150].target) << "stood up, period " << period;
}

// The fall trip: a frozen network the robot fell under stands it up held at neutral, and stays
// held; a robot that fell with its masses held (none's fall) trips nothing.
TEST(BalanceControllerFalls, AFallUnderTheNetworkHoldsItForGood) {
  Rig rig;
  rig.k.fall_trip = true;
  BalanceController steering(rig.k, rig.p), held(rig.k, rig.p);
  steering.set_learning(false);
  held.set_learning(false);
  held.hold_at_neutral();
  const std::vector<Command> out = drive_falling(steering, rig.h, 0, 300, 100, 150);
  EXPECT_NE(out[99].target, (std::array<double, 3>{}));
  for (int period = 100; period < 300; ++period)
    EXPECT_EQ(out[period].target, (std::array<double, 3>{})) << "fallen or stood up, period " << period;
  EXPECT_EQ(steering.counters().fall_trips.load(), 1u);
  EXPECT_EQ(steering.counters().trips.load(), 1u);
  EXPECT_EQ(steering.counters().stand_ups.load(), 1u);
  EXPECT_TRUE(steering.guard_holding());
  // A second fall, held: not the network's.
  (void)drive_falling(steering, rig.h, 300, 400, 320, 340);
  EXPECT_EQ(steering.counters().fall_trips.load(), 1u);

  (void)drive_falling(held, rig.h, 0, 200, 100, 150);
  EXPECT_EQ(held.counters().fall_trips.load(), 0u);
  EXPECT_EQ(held.counters().trips.load(), 0u);

  // reset() forgets the trip: the network steers again.
  steering.reset(rig.p);
  steering.set_learning(false);
  EXPECT_FALSE(steering.guard_holding());
  EXPECT_NE(drive_falling(steering, rig.h, 0, 100, 200, 200)[99].target, (std::array<double, 3>{}));
}

// While learning with the guard on, the fall trip is the guard's business, as the oscillation
// watch's trip is: P holds the masses until the learner answers; with no window judged within the
// limit yet (no best set to put back), the answer is a hold.
TEST(BalanceControllerFalls, AFallWhileLearningIsTheGuardsToAnswer) {
  Rig rig;
  rig.k.fall_trip = true;
  ASSERT_GT(rig.k.guard_window_s, 0.0);
  BalanceController learning(rig.k, rig.p);
  learning.set_learning(true);
  const std::vector<Command> out = drive_falling(learning, rig.h, 0, 200, 100, 150);
  EXPECT_NE(out[99].target, (std::array<double, 3>{}));
  for (int period = 150; period < 200; ++period)  // stood up, the learner not asked yet
    EXPECT_EQ(out[period].target, (std::array<double, 3>{})) << "period " << period;
  EXPECT_EQ(learning.counters().fall_trips.load(), 1u);
  EXPECT_EQ(learning.counters().trips.load(), 0u);  // (not a hold of P's own)
  EXPECT_EQ(learning.counters().guard_holds.load(), 0u);
  (void)learning.learn([] { return 0.0; });
  EXPECT_EQ(learning.counters().guard_holds.load(), 1u);
  EXPECT_TRUE(learning.guard_holding());
}

// A sensor that turns with the robot (Measurement::up, the biped's inclinometer) has the trunk's
// weight taken off along its own vertical: a trunk tilted by 0.15 rad, pushed alike in the sensor
// frame, steers as an upright one. Without it, W sin(0.15) = 19 N on Z would read as a push.
TEST(BalanceControllerTilt, ATiltedSensorHasTheWeightTakenOffAlongItsVertical) {
  const Rig rig;
  auto drive = [&](BalanceController& controller, double tilt) {
    const std::array<double, 3> up{0.0, std::cos(tilt), -std::sin(tilt)};
    std::vector<Command> out;
    for (int period = 0; period < 200; ++period) {
      for (int i = 0; i < rig.per; ++i) {
        Measurement m;
        m.time = (period * rig.per + i) * rig.h;
        m.up = up;
        const std::array<double, 3> push{8.0 * std::sin(3.0 * m.time), 2.0 * std::cos(5.0 * m.time),
                                         6.0 * std::sin(2.0 * m.time)};
        for (int a = 0; a < 3; ++a) m.wrench.force[a] = rig.k.weight_N * up[a] + push[a];
        m.encoder = {0.002 * std::sin(4.0 * m.time), 0.0, -0.001};
        controller.measure(m);
      }
      out.push_back(controller.propagate((period + 1) * rig.per * rig.h, {}));
    }
    return out;
  };
  BalanceController upright(rig.k, rig.p), tilted(rig.k, rig.p);
  upright.set_learning(false);
  tilted.set_learning(false);
  const std::vector<Command> a = drive(upright, 0.0), b = drive(tilted, 0.15);
  double differs = 0.0, moves = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int axis = 0; axis < 3; ++axis) {
      differs = std::max(differs, std::abs(a[i].target[axis] - b[i].target[axis]));
      moves = std::max(moves, std::abs(a[i].target[axis]));
    }
  EXPECT_GT(moves, 1e-3);  // it steers: the comparison is not of two idle controllers
  EXPECT_LT(differs, 1e-9);
}

// reset() in the middle of a period forgets its measurements, the tilted weight's share with the
// rest: what follows steers as on a controller made new.
TEST(BalanceControllerTilt, AResetMidPeriodForgetsTheTiltedMeasurements) {
  const Rig rig;
  auto measurement = [&](double time, double tilt) {
    Measurement m;
    m.time = time;
    m.up = {0.0, std::cos(tilt), -std::sin(tilt)};
    for (int a = 0; a < 3; ++a) m.wrench.force[a] = rig.k.weight_N * m.up[a] + (a == 0 ? 4.0 : 0.0);
    return m;
  };
  BalanceController reset(rig.k, rig.p), fresh(rig.k, rig.p);
  reset.set_learning(false);
  fresh.set_learning(false);
  for (int i = 0; i < rig.per / 2; ++i) reset.measure(measurement(i * rig.h, 0.4));  // half a period, tilted
  reset.reset(rig.p);
  for (int period = 0; period < 20; ++period) {
    for (int i = 0; i < rig.per; ++i) {
      const Measurement m = measurement((period * rig.per + i) * rig.h, 0.0);
      reset.measure(m);
      fresh.measure(m);
    }
    const double now = (period + 1) * rig.per * rig.h;
    EXPECT_EQ(reset.propagate(now, {}).target, fresh.propagate(now, {}).target) << "period " << period;
  }
}

// reset() puts a controller back as it was made: after pushes, learning, replay and the guards'
// windows, and a reset, it steers and learns as a new one does, bit for bit, and a reader of its
// samples attached before the reset reads on, into the new run.
TEST(BalanceControllerReset, IsANewControllerWhoseStreamsGoOn) {
  const ExperimentConfig c = load_experiment(ROBIAN_RESOURCES "/experiments/improved.json");
  const ControllerConfig k = controller_config(c, c.controller.error_mode);
  ASSERT_TRUE(k.replay && k.guard_window_s > 0 && k.trip_window_s > 0);
  const Parameters p = initial_parameters(k.spec, c.init, 5);
#ifdef ROBIAN_SANITIZED
  constexpr double kSeconds = 10.0;  // ten times slower there, beside real-time tests
#else
  constexpr double kSeconds = 15.0;
#endif
  const std::size_t steps = static_cast<std::size_t>(std::lround(kSeconds / k.spec.dt));
  auto run = [&](BalanceController& controller, std::uint64_t seed) {
    OdeTorso torso(experiment_torso(c));
    PushScheduleConfig schedule = c.pushes;
    schedule.seed = seed;
    PushSchedule pushes(schedule);
    RunPlan plan;
    plan.seconds = kSeconds;
    plan.learn = true;
    plan.disturbance = pushes_of(&pushes);
    run_lockstep(torso, controller, c.schedule, plan);
  };
  BalanceController used(k, p), fresh(k, p);
  RecordStream<StepSample>::Reader reader(used.streams().samples);
  run(used, 7);
  ASSERT_GT(used.counters().applied.load(), 0u);
  ASSERT_GT(used.counters().replay_rollouts.load(), 0u);
  ASSERT_NE(used.parameters().flat(), p.flat());
  std::size_t first_run = 0;
  reader.drain([&](const StepSample&) { ++first_run; });
  EXPECT_EQ(first_run, steps);

  // A set of another network's shape is refused, and changes nothing.
  const Parameters other =
      initial_parameters(NetworkSpec{Topology{6, 2, 3}, Activation::kTanh, 0.01}, c.init, 5);
  const std::uint64_t propagations = used.counters().propagations.load();
  EXPECT_THROW(used.reset(other), std::invalid_argument);
  EXPECT_EQ(used.counters().propagations.load(), propagations);

  used.reset(p);
  EXPECT_EQ(used.counters().propagations.load(), 0u);
  EXPECT_EQ(used.counters().replay_rollouts.load(), 0u);
  EXPECT_EQ(used.parameters().flat(), p.flat());
  EXPECT_EQ(used.parameter_version(), 0u);
  run(used, 8);
  run(fresh, 8);
  EXPECT_EQ(used.parameters().flat(), fresh.parameters().flat());
  EXPECT_EQ(used.parameter_version(), fresh.parameter_version());
  for (auto member : {&ControllerCounters::propagations, &ControllerCounters::learning_iterations,
                      &ControllerCounters::applied, &ControllerCounters::guard_windows,
                      &ControllerCounters::trip_windows, &ControllerCounters::replay_accepted,
                      &ControllerCounters::replay_rollouts, &ControllerCounters::history_gaps})
    EXPECT_EQ((used.counters().*member).load(), (fresh.counters().*member).load());
  std::vector<StepSample> after, new_one;
  reader.drain([&](const StepSample& s) { after.push_back(s); });
  RecordStream<StepSample>::Reader fresh_reader(fresh.streams().samples);
  fresh_reader.drain([&](const StepSample& s) { new_one.push_back(s); });
  ASSERT_EQ(after.size(), steps);
  ASSERT_EQ(after.size(), new_one.size());
  for (std::size_t i = 0; i < after.size(); ++i) {
    ASSERT_EQ(after[i].time, new_one[i].time) << i;
    ASSERT_EQ(after[i].force, new_one[i].force) << i;
    ASSERT_EQ(after[i].output, new_one[i].output) << i;
    ASSERT_EQ(after[i].error, new_one[i].error) << i;
    ASSERT_EQ(after[i].version, new_one[i].version) << i;
  }
}

}  // namespace
}  // namespace robian
