// A 10 s real-time run under ThreadSanitizer (the runtime_tsan_tests target): the two engine
// threads, an observer draining telemetry and changing eta and W_T live, and a command thread
// replacing the network. Any data race fails the test (TSAN_OPTIONS=halt_on_error=1).
#include <gtest/gtest.h>

#include <cstdlib>
#include <thread>

#include "plant/ode_torso.h"
#include "runtime/balance_controller.h"
#include "runtime/schedulers.h"

namespace robian {
namespace {

TEST(RealtimeUnderTsan, TenSecondsWithLiveChangesAndObservers) {
  const char* env = std::getenv("ROBIAN_TSAN_SECONDS");
  const double seconds = env ? std::atof(env) : 10.0;
  TorsoConfig torso;
  OdeTorso plant(torso);
  PushScheduleConfig pc;
  pc.start_s = 0.2;
  pc.length_s = seconds + 1.0;
  pc.phases = {PushPhase{Axis::kX, 4, {6, 20}, {0.1, 0.4}, {0.3, 0.8}, 0.5},
               PushPhase{Axis::kZ, 4, {6, 20}, {0.1, 0.4}, {0.3, 0.8}, 0.5}};
  PushSchedule pushes(pc);
  ControllerConfig k;
  k.weight_N = torso.total_mass() * torso.gravity;
  k.max_window = 40;
  k.error_mode = ErrorMode::kSensitivity;
  const Parameters initial = initial_parameters(k.spec, InitRanges{}, 5);
  BalanceController controller(k, initial);
  RecordStream<StepSample>::Reader samples(controller.streams().samples);
  RecordStream<TaskEvent>::Reader p_events(controller.streams().propagation_events),
      l_events(controller.streams().learning_events);
  std::uint64_t seen = 0;
  TimingSummary summary;
  int changes = 0;
  RunPlan plan;
  plan.seconds = seconds;
  plan.disturbance = pushes_of(&pushes);
  plan.realtime_privileges = false;
  plan.observe_every_s = 0.02;
  plan.observer = [&](double t) {
    samples.drain([&](const StepSample&) { ++seen; });
    p_events.drain([&](const TaskEvent& e) { summary.add(e); });
    l_events.drain([&](const TaskEvent& e) { summary.add(e); });
    if (t > 0.5 * (changes + 1) && changes < 2 * static_cast<int>(seconds)) {
      LearnerSettings s = controller.learner_settings();
      s.window = 5 + (changes * 7) % 30;
      s.eta = 0.001 * (1 + changes % 3);
      controller.set_learner_settings(s);
      (void)controller.parameters();
      ++changes;
    }
    return true;
  };
  std::atomic<bool> done{false};
  std::thread commander([&] {
    int replaced = 0;
    while (!done.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(700));
      if (replaced++ < 3) controller.replace_parameters(initial);
      (void)controller.effective_window();
    }
  });
  const RunResult r = run_realtime(plant, controller, Schedule{}, plan);
  done = true;
  commander.join();
  EXPECT_NEAR(r.simulated_s, seconds, 1e-9);
  EXPECT_EQ(controller.counters().propagations.load(),
            static_cast<std::uint64_t>(std::lround(seconds * 100)));
  EXPECT_GT(controller.counters().applied.load(), 0u);
  EXPECT_GT(changes, 0);
  EXPECT_GT(seen, 0u);
}

}  // namespace
}  // namespace robian
