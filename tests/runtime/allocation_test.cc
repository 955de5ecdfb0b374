// The propagation path allocates nothing (issue: "no allocation, lock, I/O or exception on the
// propagation path"), and neither does a learning iteration: Measure, P, A-D and the
// telemetry they publish, once warm, with a plant stepping and an observer draining.
#include <gtest/gtest.h>

#include <cmath>

#include "plant/ode_torso.h"
#include "runtime/balance_controller.h"
#include "runtime/schedulers.h"
#include "tests/counting_allocator.h"

namespace robian {
namespace {

struct Case {
  const char* name;
  ErrorMode mode;
  bool guard_and_average = false;
  // 0: none, 1: replay with the acceptance test, 2: without, beside the on-line step, 3: whole
  // episodes (the pushes then come with quiet between them, for episodes to end).
  int replay = 0;
  bool falls = false;  // the stance says the robot lies now and then: P's gap and its stand-up
};

TEST(RuntimeSteadyState, MeasurePropagateAndLearnAllocateNothing) {
  for (const Case& mode_case :
       {Case{"paper", ErrorMode::kPaper}, Case{"sensitivity", ErrorMode::kSensitivity},
        Case{"closed loop, guard, average", ErrorMode::kClosedLoop, true},
        Case{"replay, acceptance", ErrorMode::kClosedLoop, true, 1},
        Case{"replay and on-line step", ErrorMode::kClosedLoop, false, 2},
        Case{"replay, whole episodes", ErrorMode::kClosedLoop, false, 3},
        Case{"replay, falls and stand-ups", ErrorMode::kClosedLoop, true, 2, true}}) {
    const ErrorMode mode = mode_case.mode;
    TorsoConfig torso;
    OdeTorso plant(torso);
    ControllerConfig k;
    k.error_mode = mode;
    k.weight_N = torso.total_mass() * torso.gravity;
    k.model_torso = torso;
    for (int a = 0; a < 3; ++a) k.stroke_m[a] = torso.actuator[a].stroke_m;
    if (mode == ErrorMode::kClosedLoop) {
      k.force_input = ForceInput::kPushEstimate;
      k.learner.step_rule = StepRule::kNormalized;
      k.position_cost = 0.03;
    }
    if (mode_case.guard_and_average) {
      k.guard_window_s = 1.0;
      k.guard_revert_above = 1e6;  // judged, never reverting
      k.average_updates = 20;
    }
    if (mode_case.replay) {
      ReplaySettings r;
      r.onset_threshold = 0.05;
      r.episode_steps = 40;
      r.warmup_steps = 5;
      r.quiet_every = 50;
      r.capacity = 4;
      r.holdout_capacity = 2;
      r.holdout_every = 2;
      r.acceptance = mode_case.replay == 1;
      r.online_step = mode_case.replay == 2;
      if (mode_case.replay == 3) {
        r.episode_steps = 200;
        r.follow_steps = 20;
      }
      r.steps_per_period = 2;
      k.replay = r;
    }
    BalanceController controller(k, initial_parameters(k.spec, InitRanges{}, 2));
    RecordStream<StepSample>::Reader samples(controller.streams().samples);
    auto clock = [] { return 0.0; };
    Command c;  // held between P's, as the schedulers hold it
    auto tick = [&](long i) {
      Measurement m = plant.measure();
      if (mode_case.falls) {
        m.stance.known = true;
        m.stance.fallen = (i >= 4000 && i < 4500) || (i >= 6000 && i < 6300);
      }
      controller.measure(m);
      if (i % 10 == 0) {
        c = controller.propagate(m.time, {5.0, 0.0, -3.0});
        const double on = mode_case.replay != 3 || std::fmod(m.time, 2.0) < 0.5 ? 1.0 : 0.0;
        plant.set_external_force({ExternalForce::Body::kTrunk,
                                  {on * 5.0 * std::sin(3 * m.time), 0.0, on * 4.0 * std::cos(2 * m.time)}});
        plant.advance(c);
        if (i % 100 == 0) (void)controller.learn(clock);
        samples.drain([](const StepSample&) {});
      } else {
        plant.advance(c);
      }
    };
    for (long i = 0; i < 3000; ++i) tick(i);  // warm: windows full, rings wrapped once
    const long probe = robian::testing::heap_allocations.load();
    ::operator delete(::operator new(16));  // the counter counts (guards an optimised-away check)
    ASSERT_GT(robian::testing::heap_allocations.load(), probe);
    const long before = robian::testing::heap_allocations.load();
    for (long i = 3000; i < 8000; ++i) tick(i);
    EXPECT_EQ(robian::testing::heap_allocations.load() - before, 0) << mode_case.name;
    const bool acceptance = mode_case.replay == 1;
    if (acceptance) {
      // The held-out episodes veto most steps here (measured: 7 accepted, 83 rejected): both of
      // the test's paths ran, each allocating nothing.
      EXPECT_GE(controller.counters().replay_accepted.load(), 3u) << mode_case.name;
      EXPECT_GE(controller.counters().replay_rejected.load(), 10u) << mode_case.name;
      EXPECT_GE(controller.counters().applied.load(), 3u) << mode_case.name;
    } else {
      EXPECT_GT(controller.counters().applied.load(), 40u) << mode_case.name;
    }
    if (mode_case.replay) {
      if (!acceptance) {
        EXPECT_GT(controller.counters().replay_accepted.load(), 10u) << mode_case.name;
      }
      std::uint64_t stored = 0;
      for (const auto& count : controller.counters().replay_stored) stored += count.load();
      EXPECT_GT(stored, 2u) << mode_case.name << ": episodes stored, all classes";
      if (mode_case.replay == 3) {  // whole push episodes were kept, not only quiet ones
        EXPECT_GT(
            controller.counters().replay_stored[0].load() + controller.counters().replay_stored[2].load(),
            0u);
      }
    }
    if (mode_case.guard_and_average) {
      EXPECT_GT(controller.counters().guard_windows.load(), 3u) << mode_case.name;
    }
    if (mode_case.falls) {
      // Each period with a measurement lying: P at ticks 4000..4490 and 6000..6290.
      EXPECT_EQ(controller.counters().fallen_steps.load(), 51u + 31u) << mode_case.name;
      EXPECT_EQ(controller.counters().stand_ups.load(), 2u) << mode_case.name;
    }
  }
}

}  // namespace
}  // namespace robian
