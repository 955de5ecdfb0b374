// "Allocation-free in steady state" as a tested property: this executable replaces the global
// allocation functions with counting ones and checks that propagation and whole learning
// iterations allocate nothing once constructed.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/history.h"
#include "engine/tdbptt.h"
#include "tests/counting_allocator.h"
#include "tests/engine/test_networks.h"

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
  Eigen::VectorXd u = Eigen::VectorXd::Constant(s.inputs, 0.1);
  Eigen::VectorXd e(s.outputs);
  double force = 0.0;

  // Malloc counting works at all (guards against an optimised-away check).
  const long probe = robian::testing::heap_allocations.load();
  ::operator delete(::operator new(16));
  ASSERT_GT(robian::testing::heap_allocations.load(), probe);

  const long before = robian::testing::heap_allocations.load();
  for (int t = 0; t < 5 * s.window; ++t) {
    force = 0.5 * std::sin(0.1 * t);
    e.setConstant(force);
    propagate(spec, learner.parameters(), u, state);
    history.push(state.y_prev, state.f, e, learner.version());
    if (t % 3 == 2) (void)learner.iterate(history);
  }
  EXPECT_EQ(robian::testing::heap_allocations.load() - before, 0) << "heap allocations in steady state";
  EXPECT_GT(learner.applied_steps(), 0u);
}

INSTANTIATE_TEST_SUITE_P(Sizes, SteadyState,
                         ::testing::Values(Shape{6, 5, 3, 10}, Shape{10, 44, 10, 50},
                                           Shape{20, 216, 20, 100}));

}  // namespace
}  // namespace robian
