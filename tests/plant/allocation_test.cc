// A simulation step allocates nothing once warm: counts both C++ allocations and ODE's own
// (through ODE's allocation hooks).
#include <gtest/gtest.h>
#include <ode/ode.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "plant/ode_torso.h"
#include "plant/pushes.h"
#include "tests/counting_allocator.h"

namespace {
std::atomic<long> g_ode{0};
void* ode_alloc(dsizeint size) {
  ++g_ode;
  return std::malloc(size);
}
void* ode_realloc(void* p, dsizeint, dsizeint size) {
  ++g_ode;
  return std::realloc(p, size);
}
void ode_free(void* p, dsizeint) { std::free(p); }
}  // namespace

namespace robian {
namespace {

TEST(PlantSteadyState, TorsoStepAllocatesNothing) {
  dSetAllocHandler(ode_alloc);
  dSetReallocHandler(ode_realloc);
  dSetFreeHandler(ode_free);
  TorsoConfig config;
  OdeTorso torso(config);
  PushScheduleConfig pc;
  pc.phases = {PushPhase{}, PushPhase{Axis::kZ}};
  PushSchedule pushes(pc);
  Command cmd;
  auto run = [&](int from, int to) {
    for (int k = from; k < to; ++k) {
      const double t = 0.001 * k;
      cmd.target = {0.05 * std::sin(6.0 * t), 0.02 * std::sin(4.0 * t), 0.05 * std::cos(5.0 * t)};
      torso.set_external_force({ExternalForce::Body::kTrunk, pushes.force_at(t)});
      torso.advance(cmd);
    }
  };
  run(0, 100);  // warm-up: ODE sizes its step arena on the first steps
  const long cxx = robian::testing::heap_allocations, ode = g_ode;
  ASSERT_GT(ode, 0) << "ODE's allocation hooks were not used";
  run(100, 20000);
  EXPECT_EQ(robian::testing::heap_allocations - cxx, 0);
  EXPECT_EQ(g_ode - ode, 0);
}

}  // namespace
}  // namespace robian
