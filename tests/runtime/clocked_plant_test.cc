// The simulated torso on its own clock (runtime/clocked_plant.h): stepped by hand it is the
// lockstep tick exactly; in real time it runs on a thread of its own, which alone calls its
// disturbance, and the propagation thread sees each measurement with the push applied from it.
#include "runtime/clocked_plant.h"

#include <gtest/gtest.h>

#include <cmath>
#include <mutex>
#include <set>
#include <thread>

#include "plant/ode_torso.h"
#include "runtime/experiment.h"
#include "runtime/references.h"
#include "runtime/schedulers.h"

namespace robian {
namespace {

TorsoConfig default_torso() {
  return load_torso_config(std::string(ROBIAN_RESOURCES) + "/plant/robian-torso.json");
}

std::array<double, 3> push_at(double t) {  // a push on X from 0.1 s to 0.3 s, then one on Z
  if (t >= 0.1 && t < 0.3) return {40.0, 0.0, 0.0};
  if (t >= 0.35 && t < 0.45) return {0.0, 0.0, -25.0};
  return {};
}

TEST(ClockedPlant, SteppedByHandItIsTheLockstepTickBitForBit) {
  OdeTorso direct(default_torso());
  ClockedPlant clocked(std::make_unique<OdeTorso>(default_torso()));
  clocked.set_disturbance(push_at);
  for (int k = 0; k < 600; ++k) {
    // The lockstep order: measure, the push at its time, the command, one step.
    const Measurement m = direct.measure();
    const Measurement c = clocked.measure();
    ASSERT_EQ(m.time, c.time) << k;
    ASSERT_EQ(m.wrench.force, c.wrench.force) << k;
    ASSERT_EQ(m.wrench.moment, c.wrench.moment) << k;
    ASSERT_EQ(m.encoder, c.encoder) << k;
    ASSERT_EQ(clocked.applied_push(), push_at(c.time)) << k;
    const Command command{{0.02 * std::sin(0.05 * k), 0.0, -0.01 * std::cos(0.03 * k)}};
    direct.set_external_force({ExternalForce::Body::kTrunk, push_at(m.time)});
    direct.advance(command);
    clocked.advance(command);  // published; the next step takes it
    clocked.step();
  }
  EXPECT_NEAR(clocked.measure().time, 0.6, 1e-9);
  // The pushes are the plant's own: nothing of it is disturbable from the controller's side.
  EXPECT_EQ(clocked.disturbable(), nullptr);
  const Command last{{0.01, 0.0, 0.0}};
  clocked.advance(last);
  clocked.step();
  direct.set_external_force({ExternalForce::Body::kTrunk, push_at(direct.measure().time)});
  direct.advance(last);
  EXPECT_EQ(direct.measure().wrench.force, clocked.measure().wrench.force);
}

TEST(ClockedPlant, ResetPutsItBackAtRestAndPublishesThat) {
  ClockedPlant clocked(std::make_unique<OdeTorso>(default_torso()));
  clocked.set_disturbance(push_at);
  clocked.advance(Command{{0.05, 0.0, 0.0}});
  for (int k = 0; k < 300; ++k) clocked.step();
  EXPECT_GT(clocked.measure().time, 0.29);
  clocked.reset();
  const Measurement m = clocked.measure();
  EXPECT_EQ(m.time, 0.0);
  EXPECT_EQ(m.encoder, (std::array<double, 3>{}));
  for (int k = 0; k < 50; ++k) clocked.step();  // the old command is gone: the masses stay at rest
  EXPECT_NEAR(clocked.measure().encoder[0], 0.0, 1e-4);
}

TEST(ClockedPlant, InRealTimeItStepsOnItsOwnThreadAndPPairsEachMeasurementWithItsPush) {
  const ExperimentConfig config = load_experiment(std::string(ROBIAN_RESOURCES) + "/experiments/paper.json");
  const ControllerConfig k = controller_config(config, config.controller.error_mode);
  BalanceController controller(k, initial_parameters(k.spec, config.init, config.seed));
  ClockedPlant clocked(std::make_unique<OdeTorso>(experiment_torso(config)));
  std::mutex mutex;
  std::set<std::thread::id> disturbance_threads;
  long calls = 0;
  std::vector<std::pair<double, std::array<double, 3>>> seen;
  seen.reserve(1000);
  std::thread::id measuring_thread;
  RunPlan plan;
  plan.seconds = 0.5;
  plan.learn = true;
  plan.realtime_privileges = false;
  plan.clocked_plant = &clocked;
  // The run's disturbance, handed to the plant's thread by run_realtime.
  plan.disturbance = [&](double t) {
    std::lock_guard lock(mutex);  // (the test's bookkeeping only; the plant's thread is alone here)
    disturbance_threads.insert(std::this_thread::get_id());
    ++calls;
    return push_at(t);
  };
  plan.on_measurement = [&](const Measurement& m, const std::array<double, 3>& external) {
    if (seen.size() < seen.capacity()) seen.emplace_back(m.time, external);
    measuring_thread = std::this_thread::get_id();
  };
  const RunResult r = run_realtime(clocked, controller, config.schedule, plan);
  EXPECT_FALSE(r.stopped_early);
  // Exactly one step per sensor period of the run, whatever the load: the plant's time is the run's.
  EXPECT_NEAR(clocked.measure().time, 0.5, 1e-9);
  EXPECT_EQ(calls, 1 + 500);  // the hand-over's, at the plant's time 0, then one per step
  // The disturbance ran on one thread, the plant's: neither this one nor the propagation thread.
  ASSERT_EQ(disturbance_threads.size(), 2u);  // the hand-over's call here, then the plant's
  EXPECT_EQ(disturbance_threads.count(std::this_thread::get_id()), 1u);
  EXPECT_EQ(disturbance_threads.count(measuring_thread), 0u);
  // Every measurement P's thread saw came with the push applied from its time on.
  ASSERT_EQ(seen.size(), 500u);
  for (const auto& [t, external] : seen) ASSERT_EQ(external, push_at(t)) << t;
  // Under load a release may find the same measurement twice; most find their own.
  std::set<double> times;
  for (const auto& s : seen) times.insert(s.first);
  EXPECT_GT(times.size(), 250u);
}

TEST(ClockedPlant, AStoppedRunStopsThePlantsThreadToo) {
  const ExperimentConfig config = load_experiment(std::string(ROBIAN_RESOURCES) + "/experiments/paper.json");
  const ControllerConfig k = controller_config(config, config.controller.error_mode);
  BalanceController controller(k, initial_parameters(k.spec, config.init, config.seed));
  ClockedPlant clocked(std::make_unique<OdeTorso>(experiment_torso(config)));
  RunPlan plan;
  plan.seconds = 60.0;
  plan.realtime_privileges = false;
  plan.clocked_plant = &clocked;
  plan.observe_every_s = 0.02;
  plan.observer = [](double at) { return at < 0.2; };
  const RunResult r = run_realtime(clocked, controller, config.schedule, plan);
  EXPECT_TRUE(r.stopped_early);
  const double stopped_at = clocked.measure().time;
  EXPECT_LT(stopped_at, 5.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(clocked.measure().time, stopped_at);  // nothing steps it any more
}

}  // namespace
}  // namespace robian
