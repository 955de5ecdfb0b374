// "Allocation-free in steady state" as a tested property: this executable replaces the global
// allocation functions with counting ones and checks that propagation and whole learning
// iterations allocate nothing once constructed.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "engine/error_signal.h"
#include "engine/history.h"
#include "engine/tdbptt.h"
#include "tests/engine/test_networks.h"

namespace {
std::atomic<long> g_allocations{0};
}

// The replacements below pair malloc with free by design; GCC cannot see that.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const auto a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace robian {
namespace {

struct Shape {
  int inputs, hidden, outputs, window;
};

class SteadyState : public ::testing::TestWithParam<Shape> {};

TEST_P(SteadyState, PropagationAndLearningAllocateNothing) {
  const Shape s = GetParam();
  const NetworkSpec spec = testing::make_spec(s.inputs, s.hidden, s.outputs);
  LearnerSettings ls;
  ls.window = s.window;
  ls.clip_norm = 10.0;
  TdbpttLearner learner(spec, initial_parameters(spec, InitRanges{}, 1), ls, s.window);
  History history(spec, s.window);
  PropagationState state(spec);
  ForceErrorSignal signal;
  signal.channels.assign(static_cast<std::size_t>(s.outputs), {Axis::kX, 1.0});
  Eigen::VectorXd u = Eigen::VectorXd::Constant(s.inputs, 0.1);
  Eigen::VectorXd e(s.outputs);
  Wrench w;

  // Malloc counting works at all (guards against an optimised-away check).
  const long probe = g_allocations.load();
  ::operator delete(::operator new(16));
  ASSERT_GT(g_allocations.load(), probe);

  const long before = g_allocations.load();
  for (int t = 0; t < 5 * s.window; ++t) {
    w.force[0] = 0.5 * std::sin(0.1 * t);
    signal.compute(w, e);
    propagate(spec, learner.parameters(), u, state);
    history.push(state.y_prev, state.f, e, learner.version());
    if (t % 3 == 2) (void)learner.iterate(history);
  }
  EXPECT_EQ(g_allocations.load() - before, 0) << "heap allocations in steady state";
  EXPECT_GT(learner.applied_steps(), 0u);
}

INSTANTIATE_TEST_SUITE_P(Sizes, SteadyState,
                         ::testing::Values(Shape{6, 5, 3, 10}, Shape{10, 44, 10, 50},
                                           Shape{20, 216, 20, 100}));

}  // namespace
}  // namespace robian
