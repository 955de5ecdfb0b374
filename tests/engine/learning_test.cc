// On-line learning through the full loop (propagate, store, learn), on problems whose answer
// is known: tracking a target trajectory, and recovering a required time constant.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/history.h"
#include "engine/tdbptt.h"
#include "tests/engine/test_networks.h"

namespace robian {
namespace {

// Runs `steps` propagation steps of on-line learning (or none, if learn is false) on a
// tracking task and returns the mean of 0.5 |y - target|^2 over the last `measure` steps.
template <typename Target, typename Input>
double track(TdbpttLearner& learner, int steps, int measure, int learn_every, bool learn, Target target,
             Input input) {
  const NetworkSpec& spec = learner.spec();
  const int m = spec.topology.outputs;
  History history(spec, learner.settings().window);
  PropagationState state(spec);
  Eigen::VectorXd u(spec.topology.inputs), goal(m), e(m);
  double cost = 0.0;
  for (int t = 0; t < steps; ++t) {
    const double time = t * spec.dt;
    input(time, u);
    propagate(spec, learner.parameters(), u, state);
    target(time, goal);
    e = state.y.tail(m) - goal;  // supervised tracking: the derivative of 0.5 |y - goal|^2
    history.push(state.y_prev, state.f, e, learner.version());
    if (learn && t % learn_every == learn_every - 1) (void)learner.iterate(history);
    if (t >= steps - measure) cost += 0.5 * e.squaredNorm();
  }
  return cost / measure;
}

TEST(OnlineLearning, TrackingATargetLowersItsLossTenfold) {
  // Two inputs carry a slow sine and cosine; the output must follow a phase-shifted, scaled
  // sine. The network must learn weights, biases and time constants together.
  const NetworkSpec spec = testing::make_spec(2, 4, 1, Activation::kTanh, 0.01);
  auto input = [](double t, Eigen::VectorXd& u) { u << std::sin(2.0 * t), std::cos(2.0 * t); };
  auto target = [](double t, Eigen::VectorXd& g) { g << 0.6 * std::sin(2.0 * t + 0.8); };
  InitRanges ranges;
  ranges.weight_min = -1.0;
  ranges.weight_max = 1.0;
  ranges.tau_max = 0.3;
  const Parameters initial = initial_parameters(spec, ranges, 2024);
  LearnerSettings ls;
  ls.window = 20;
  ls.eta = 2.0;
  const int period = 314;  // one target period (2 pi / 2 s) in 10 ms steps

  TdbpttLearner frozen(spec, initial, ls, ls.window);
  const double before = track(frozen, 3 * period, period, 10, false, target, input);
  TdbpttLearner learner(spec, initial, ls, ls.window);
  (void)track(learner, 200 * period, period, 10, true, target, input);
  const double after = track(learner, 3 * period, period, 10, false, target, input);
  EXPECT_EQ(learner.rejected_steps(), 0u);
  EXPECT_LT(after, before / 10.0) << "before " << before << ", after " << after;
}

TEST(OnlineLearning, TimeConstantLearnsToTheRequiredValue) {
  // One input and one output neuron with fixed unit weight: the output low-pass filters the
  // input (eq. 5). The target is the same filter with T = 0.3 s; only T learns, from 0.8 s.
  const NetworkSpec spec = testing::make_spec(1, 0, 1, Activation::kTanh, 0.01);
  Parameters teacher(2);
  teacher.weights()(0, 1) = 1.0;
  teacher.tau() << spec.dt, 0.3;
  Parameters student = teacher;
  student.tau()[1] = 0.8;

  auto input = [](double t, Eigen::VectorXd& u) { u << 0.8 * std::sin(3.0 * t) + 0.5 * std::sin(7.3 * t); };
  PropagationState teacher_state(spec);
  double teacher_time = -1.0;
  auto target = [&](double t, Eigen::VectorXd& g) {
    if (t != teacher_time) {
      Eigen::VectorXd u(1);
      input(t, u);
      propagate(spec, teacher, u, teacher_state);
      teacher_time = t;
    }
    g << teacher_state.y[1];
  };

  LearnerSettings ls;
  ls.window = 50;
  ls.eta = 1.0;
  ls.learn_weights = ls.learn_bias = false;
  TdbpttLearner learner(spec, student, ls, ls.window);
  (void)track(learner, 30000, 1, 10, true, target, input);
  // The truncated window (0.5 s, under two time constants) leaves a small bias.
  EXPECT_NEAR(learner.parameters().tau()[1], 0.3, 0.3 * 0.02) << "T = " << learner.parameters().tau()[1];
  EXPECT_EQ(learner.parameters().weights()(0, 1), 1.0);
}

// The step the learner takes, as the workbench shows it: eta / (1 + k / eta_decay_updates)
// after k applied updates, eta itself without a decay.
TEST(OnlineLearning, TheCurrentStepIsEtaDecayedOverTheUpdatesApplied) {
  const NetworkSpec spec = testing::make_spec(2, 4, 1, Activation::kTanh, 0.01);
  auto input = [](double t, Eigen::VectorXd& u) { u << std::sin(2.0 * t), std::cos(2.0 * t); };
  auto target = [](double t, Eigen::VectorXd& g) { g << 0.6 * std::sin(2.0 * t + 0.8); };
  LearnerSettings ls;
  ls.window = 20;
  ls.eta = 0.5;
  ls.eta_decay_updates = 40.0;
  TdbpttLearner learner(spec, initial_parameters(spec, InitRanges{}, 3), ls, ls.window);
  EXPECT_DOUBLE_EQ(learner.current_eta(), 0.5);
  (void)track(learner, 1000, 1, 10, true, target, input);
  const auto k = static_cast<double>(learner.applied_steps());
  ASSERT_GT(k, 50.0);
  EXPECT_DOUBLE_EQ(learner.current_eta(), 0.5 / (1.0 + k / 40.0));
  ls.eta_decay_updates = 0.0;
  learner.set_settings(ls);
  EXPECT_DOUBLE_EQ(learner.current_eta(), 0.5);
}

}  // namespace
}  // namespace robian
