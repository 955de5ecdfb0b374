// The real-time executor (runtime/realtime_executor.h): its threads are made once and parked
// between runs; a start goes on from the tick it left, with the instance numbers in order; a
// pause parks every thread before it returns; a rewind makes the next start a fresh run's; a
// bounded plan ends on its own with exactly its ticks' plant steps; bad commands are refused.
#include "runtime/realtime_executor.h"

#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "plant/ode_torso.h"

namespace robian {
namespace {

void wait_for(const std::function<bool()>& done, double seconds = 10.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done() && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
}

// A torso on its own clock under a small controller, the plan's hooks counting what they see.
struct Rig {
  Rig() : clocked(std::make_unique<OdeTorso>(TorsoConfig{})), controller(settings(), initial()) {}
  static ControllerConfig settings() {
    ControllerConfig k;
    k.weight_N = TorsoConfig{}.total_mass() * TorsoConfig{}.gravity;
    k.max_window = 20;
    k.error_mode = ErrorMode::kSensitivity;
    return k;
  }
  static Parameters initial() { return initial_parameters(settings().spec, InitRanges{}, 3); }
  RunPlan plan(double seconds) {
    RunPlan p;
    p.seconds = seconds;
    p.realtime_privileges = false;  // a test shares the machine
    p.clocked_plant = &clocked;
    p.on_measurement = [this](const Measurement& m, const std::array<double, 3>&) {
      measurements.fetch_add(1, std::memory_order_relaxed);
      last_time.store(m.time, std::memory_order_relaxed);
      std::lock_guard lock(ids_mutex);
      if (ids.size() < 8) ids.insert(std::this_thread::get_id());
    };
    p.disturbance = [this](double) {
      std::lock_guard lock(ids_mutex);
      if (plant_ids.size() < 8) plant_ids.insert(std::this_thread::get_id());
      return std::array<double, 3>{};
    };
    return p;
  }
  ClockedPlant clocked;
  BalanceController controller;
  std::atomic<long> measurements{0};
  std::atomic<double> last_time{0.0};
  std::mutex ids_mutex;
  std::set<std::thread::id> ids, plant_ids;
};

TEST(RealtimeExecutor, PauseAndStartKeepTheSameThreadsAndGoOnFromTheTickTheyLeft) {
  Rig rig;
  RecordStream<TaskEvent>::Reader p_events(rig.controller.streams().propagation_events),
      l_events(rig.controller.streams().learning_events);
  RealtimeExecutor ex(rig.clocked, rig.controller, Schedule{},
                      rig.plan(std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(ex.running());
  std::vector<std::uint64_t> p_instances, l_instances;
  auto drain = [&] {
    p_events.drain([&](const TaskEvent& e) { p_instances.push_back(e.index); });
    l_events.drain([&](const TaskEvent& e) {
      if (e.task == Task::kUpdate) l_instances.push_back(e.index);
    });
  };
  for (int run = 0; run < 3; ++run) {
    const double from = ex.reached_s();
    ex.start();
    EXPECT_TRUE(ex.running());
    wait_for([&] { return ex.reached_s() > from + 0.35; });
    ex.pause();
    EXPECT_FALSE(ex.running());
    drain();
  }
  // One propagation thread and one plant thread, the same through three starts. (The plant's
  // disturbance is also called once here, as the executor hands it to the plant.)
  rig.plant_ids.erase(std::this_thread::get_id());
  EXPECT_EQ(rig.ids.size(), 1u);
  ASSERT_EQ(rig.plant_ids.size(), 1u);
  EXPECT_NE(*rig.ids.begin(), *rig.plant_ids.begin());
  // The instances run on across the pauses: every P and every learning instance once, in order.
  ASSERT_GT(p_instances.size(), 100u);
  for (std::size_t i = 0; i < p_instances.size(); ++i) ASSERT_EQ(p_instances[i], i);
  ASSERT_GE(l_instances.size(), 9u);
  for (std::size_t i = 1; i < l_instances.size(); ++i) ASSERT_GT(l_instances[i], l_instances[i - 1]);
  // The plant went on too, not from 0: a pause leaves it each step its ticks were run for, and
  // perhaps the next one.
  EXPECT_GT(rig.last_time.load(), 1.0);
  const double plant_time = rig.clocked.measure().time;
  EXPECT_GE(plant_time, ex.reached_s() - 1e-9);
  EXPECT_LE(plant_time, ex.reached_s() + 0.001 + 1e-9);
  EXPECT_TRUE(ex.warnings().empty());
}

TEST(RealtimeExecutor, APauseParksEveryThreadBeforeItReturns) {
  Rig rig;
  RealtimeExecutor ex(rig.clocked, rig.controller, Schedule{},
                      rig.plan(std::numeric_limits<double>::infinity()));
  ex.start();
  wait_for([&] { return ex.reached_s() > 0.2; });
  ex.pause();
  const long measured = rig.measurements.load();
  const double reached = ex.reached_s();
  const Parameters p = rig.controller.parameters();
  std::this_thread::sleep_for(std::chrono::milliseconds(250));  // 2.5 learning periods
  EXPECT_EQ(rig.measurements.load(), measured);
  EXPECT_EQ(ex.reached_s(), reached);
  EXPECT_EQ(rig.controller.parameters().flat(), p.flat());  // the learner too
  ex.pause();                                               // a second pause: nothing to do
  EXPECT_FALSE(ex.running());
}

TEST(RealtimeExecutor, ABoundedPlanEndsOnItsOwnWithItsTicksPlantSteps) {
  Rig rig;
  RealtimeExecutor ex(rig.clocked, rig.controller, Schedule{}, rig.plan(0.3));
  ex.start();
  wait_for([&] { return ex.finished(); });
  ASSERT_TRUE(ex.finished());
  ex.pause();
  EXPECT_DOUBLE_EQ(ex.reached_s(), 0.3);
  EXPECT_EQ(rig.measurements.load(), 300);
  // 300 ticks, 300 plant steps: the next measurement is at 0.3 s.
  EXPECT_NEAR(rig.clocked.measure().time, 0.3, 1e-9);
  ex.start();  // nothing left to run
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  ex.pause();
  EXPECT_EQ(rig.measurements.load(), 300);
}

TEST(RealtimeExecutor, ARewindMakesTheNextStartAFreshRun) {
  Rig rig;
  RecordStream<TaskEvent>::Reader p_events(rig.controller.streams().propagation_events);
  RealtimeExecutor ex(rig.clocked, rig.controller, Schedule{}, rig.plan(0.2));
  ex.start();
  EXPECT_THROW(ex.rewind(), std::logic_error);  // refused while running, and nothing changes
  wait_for([&] { return ex.finished(); });
  ex.pause();
  std::uint64_t last = 0;
  p_events.drain([&](const TaskEvent& e) { last = e.index; });
  EXPECT_EQ(last, 19u);  // 20 P's in 0.2 s
  rig.clocked.reset();
  rig.controller.reset(Rig::initial());
  ex.rewind();
  EXPECT_EQ(ex.reached_s(), 0.0);
  EXPECT_FALSE(ex.finished());
  ex.start();  // the plan's 0.2 s anew
  wait_for([&] { return ex.finished(); });
  ex.pause();
  std::vector<std::uint64_t> instances;
  p_events.drain([&](const TaskEvent& e) { instances.push_back(e.index); });
  ASSERT_EQ(instances.size(), 20u);
  EXPECT_EQ(instances.front(), 0u);
  EXPECT_EQ(rig.measurements.load(), 400);
  EXPECT_NEAR(rig.clocked.measure().time, 0.2, 1e-9);
}

TEST(RealtimeExecutor, RefusesABadLengthOrScheduleNamingIt) {
  Rig rig;
  auto message = [&](double seconds, Schedule s) {
    try {
      RealtimeExecutor ex(rig.clocked, rig.controller, s, rig.plan(seconds));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message(-1.0, Schedule{}).find("run length -1 s"), std::string::npos);
  EXPECT_NE(message(std::nan(""), Schedule{}).find("run length"), std::string::npos);
  Schedule bad;
  bad.sensor_per_propagation = 0;
  EXPECT_NE(message(1.0, bad).find("propagation period"), std::string::npos);
  EXPECT_EQ(message(0.0, Schedule{}), "accepted");
}

TEST(RealtimeExecutor, DestroyedRunningItEndsItsThreads) {
  Rig rig;
  {
    RealtimeExecutor ex(rig.clocked, rig.controller, Schedule{},
                        rig.plan(std::numeric_limits<double>::infinity()));
    ex.start();
    wait_for([&] { return ex.reached_s() > 0.1; });
  }  // joins: a hang here is the test's timeout
  const long measured = rig.measurements.load();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(rig.measurements.load(), measured);
  RealtimeExecutor never_started(rig.clocked, rig.controller, Schedule{}, rig.plan(1.0));
}

}  // namespace
}  // namespace robian
