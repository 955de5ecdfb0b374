// The propagation path allocates nothing (issue: "no allocation, lock, I/O or exception on the
// propagation path"), and neither does a learning iteration: Measure, P, A-D and the
// telemetry they publish, once warm, with a plant stepping and an observer draining.
#include <gtest/gtest.h>

#include "engine/runtime/balance_controller.h"
#include "engine/runtime/schedulers.h"
#include "plant/ode_torso.h"
#include "tests/counting_allocator.h"

namespace robian {
namespace {

TEST(RuntimeSteadyState, MeasurePropagateAndLearnAllocateNothing) {
  for (ErrorMode mode : {ErrorMode::kPaper, ErrorMode::kSensitivity}) {
    TorsoConfig torso;
    OdeTorso plant(torso);
    ControllerConfig k;
    k.error_mode = mode;
    k.weight_N = torso.total_mass() * torso.gravity;
    BalanceController controller(k, initial_parameters(k.spec, InitRanges{}, 2));
    RecordStream<StepSample>::Reader samples(controller.samples());
    auto clock = [] { return 0.0; };
    auto tick = [&](long i) {
      const Measurement m = plant.measure();
      controller.measure(m);
      if (i % 10 == 0) {
        Command c = controller.propagate(m.time, {5.0, 0.0, -3.0});
        plant.set_external_force({ExternalForce::Body::kTrunk, {5.0 * std::sin(m.time), 0.0, 0.0}});
        plant.advance(c);
        if (i % 100 == 0) (void)controller.learn(clock);
        samples.drain([](const StepSample&) {});
      } else {
        plant.advance(Command{});
      }
    };
    for (long i = 0; i < 3000; ++i) tick(i);  // warm: windows full, rings wrapped once
    const long probe = robian::testing::heap_allocations.load();
    ::operator delete(::operator new(16));  // the counter counts (guards an optimised-away check)
    ASSERT_GT(robian::testing::heap_allocations.load(), probe);
    const long before = robian::testing::heap_allocations.load();
    for (long i = 3000; i < 8000; ++i) tick(i);
    EXPECT_EQ(robian::testing::heap_allocations.load() - before, 0) << to_string(mode);
    EXPECT_GT(controller.counters().applied.load(), 40u);
  }
}

}  // namespace
}  // namespace robian
