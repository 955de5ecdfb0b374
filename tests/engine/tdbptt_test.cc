#include "engine/tdbptt.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <tuple>

#include "engine/paper_loops.h"
#include "engine/trajectory.h"
#include "tests/engine/test_networks.h"

namespace robian {
namespace {

using testing::fd_gradient;
using testing::make_spec;
using testing::moderate_parameters;
using testing::smooth_trajectory;

Eigen::VectorXd small_state(const NetworkSpec& spec, std::uint64_t seed) {
  std::srand(static_cast<unsigned>(seed));
  return 0.3 * Eigen::VectorXd::Random(spec.size());
}

// Every parameter that exists, named for failure messages.
struct Entry {
  Eigen::Index index;
  std::string name;
};
std::vector<Entry> existing_parameters(const NetworkSpec& spec) {
  const int n = spec.size(), k = spec.topology.inputs;
  std::vector<Entry> out;
  for (int j = k; j < n; ++j)
    for (int i = 0; i < n; ++i)
      out.push_back({j * n + i, "w[" + std::to_string(i) + "][" + std::to_string(j) + "]"});
  for (int j = k; j < n; ++j) out.push_back({n * n + j, "b[" + std::to_string(j) + "]"});
  for (int j = k; j < n; ++j) out.push_back({n * n + n + j, "T[" + std::to_string(j) + "]"});
  return out;
}

// (inputs, hidden, outputs, window, steps, activation)
using GradCase = std::tuple<int, int, int, int, int, Activation>;
class GradientVsFiniteDifferences : public ::testing::TestWithParam<GradCase> {};

TEST_P(GradientVsFiniteDifferences, EveryParameterKind) {
  const auto [k, h, m, window, steps, activation] = GetParam();
  const NetworkSpec spec = make_spec(k, h, m, activation, 0.02);
  const Parameters p = moderate_parameters(spec, 7 + window);
  const Trajectory traj = smooth_trajectory(spec, steps, 11);
  const Eigen::VectorXd y0 = small_state(spec, 5);

  const WindowGradient g = window_gradient(spec, p, y0, traj, window);
  const std::vector<Parameters> per_step(static_cast<std::size_t>(steps), p);
  EXPECT_NEAR(g.loss, testing::window_cost(spec, per_step, per_step, y0, traj, window), 1e-14);

  double scale = 0.0;
  for (const Entry& e : existing_parameters(spec))
    scale = std::max(scale, std::abs(g.gradient.flat()[e.index]));
  ASSERT_GT(scale, 1e-6) << "degenerate case: gradient vanishes";
  for (const Entry& e : existing_parameters(spec)) {
    const double fd = fd_gradient(spec, per_step, y0, traj, window, e.index, 1e-6);
    EXPECT_NEAR(g.gradient.flat()[e.index], fd, 1e-7 * scale + 1e-9) << e.name;
  }
  // Parameters that do not exist have a zero gradient.
  const int n = spec.size();
  for (int j = 0; j < k; ++j) {
    EXPECT_EQ(g.gradient.weights().col(j).norm(), 0.0);
    EXPECT_EQ(g.gradient.bias()[j], 0.0);
    EXPECT_EQ(g.gradient.tau()[j], 0.0);
  }
  (void)n;
}

INSTANTIATE_TEST_SUITE_P(Shapes, GradientVsFiniteDifferences,
                         ::testing::Values(GradCase{1, 1, 1, 1, 3, Activation::kTanh},
                                           GradCase{2, 3, 2, 5, 12, Activation::kTanh},
                                           GradCase{2, 3, 2, 5, 12, Activation::kLogistic},
                                           GradCase{6, 5, 3, 10, 25, Activation::kTanh},
                                           GradCase{6, 5, 3, 10, 25, Activation::kLogistic},
                                           GradCase{3, 0, 2, 7, 9, Activation::kTanh},
                                           GradCase{0, 4, 1, 20, 20, Activation::kTanh},
                                           GradCase{4, 12, 4, 30, 40, Activation::kLogistic},
                                           // Over 32 driven neurons: stage B's general path.
                                           GradCase{3, 34, 2, 4, 6, Activation::kTanh}));

TEST(Tdbptt, WholeSequenceWindowIsFullBptt) {
  // With W_T = the whole sequence nothing is truncated: the gradient is that of the total cost
  // with respect to parameters acting at every step, from the true initial state.
  const NetworkSpec spec = make_spec(3, 4, 2, Activation::kTanh, 0.05);
  const Parameters p = moderate_parameters(spec, 21);
  const Trajectory traj = smooth_trajectory(spec, 30, 2);
  const Eigen::VectorXd y0 = Eigen::VectorXd::Zero(spec.size());
  const WindowGradient full = window_gradient(spec, p, y0, traj, traj.steps());
  const WindowGradient truncated = window_gradient(spec, p, y0, traj, 5);

  // Full BPTT by finite differences of the total cost (no step held constant).
  const std::vector<Parameters> per_step(30, p);
  double total = 0.0;
  {
    PropagationState s(spec);
    for (int r = 0; r < traj.steps(); ++r) {
      propagate(spec, p, traj.inputs.row(r).transpose(), s);
      total += spec.dt * traj.errors.row(r).dot(s.y.tail(2));
    }
  }
  EXPECT_NEAR(full.loss, total, 1e-13);
  double worst = 0.0;
  for (const Entry& e : existing_parameters(spec)) {
    const double fd = fd_gradient(spec, per_step, y0, traj, traj.steps(), e.index, 1e-6);
    worst = std::max(worst, std::abs(full.gradient.flat()[e.index] - fd));
  }
  EXPECT_LT(worst, 1e-8);
  // And truncation is a real approximation: a short window gives another gradient.
  EXPECT_GT((full.gradient.flat() - truncated.gradient.flat()).norm(), 1e-6);
}

TEST(Tdbptt, MatchesThePapersLoops) {
  for (Activation a : {Activation::kTanh, Activation::kLogistic}) {
    const NetworkSpec spec = make_spec(6, 5, 3, a, 0.01);
    const Parameters p = initial_parameters(spec, InitRanges{}, 99);  // Table III ranges
    const Trajectory traj = smooth_trajectory(spec, 40, 4);
    const int window = 10;
    PaperLoopsCtrnn paper(spec, p, window);
    for (int r = 0; r < traj.steps(); ++r) {
      const Eigen::VectorXd u = traj.inputs.row(r).transpose();
      const Eigen::VectorXd e = traj.errors.row(r).transpose();
      paper.step(u.data(), e.data());
    }
    paper.compute_gradient();
    const WindowGradient g = window_gradient(spec, p, Eigen::VectorXd::Zero(spec.size()), traj, window);
    EXPECT_NEAR(g.loss, paper.loss(), 1e-13);
    EXPECT_LT((g.gradient.flat() - paper.gradient().flat()).lpNorm<Eigen::Infinity>(),
              1e-12 * std::max(1.0, paper.gradient().flat().lpNorm<Eigen::Infinity>()));
  }
}

TEST(Tdbptt, WindowSpanningUpdatesUsesEachStepsParameters) {
  // Updates land inside the window (learning after every step). The gradient must be that of
  // the cost with each step's own parameter set: perturbing all sets alike by finite
  // differences gives the reference.
  const NetworkSpec spec = make_spec(2, 3, 2, Activation::kTanh, 0.02);
  const int window = 8, steps = 14;
  const Trajectory traj = smooth_trajectory(spec, steps, 8);
  LearnerSettings ls;
  ls.window = 2;
  ls.eta = 0.5;  // large on purpose: successive sets must differ visibly
  TdbpttLearner learner(spec, moderate_parameters(spec, 3), ls, window);
  History history(spec, window);
  PropagationState s(spec);
  std::vector<Parameters> used;
  for (int r = 0; r < steps; ++r) {
    used.push_back(learner.parameters());
    propagate(spec, learner.parameters(), traj.inputs.row(r).transpose(), s);
    history.push(s.y_prev, s.f, traj.errors.row(r).transpose(), learner.version());
    if (r + 1 < steps) {
      const LearnOutcome expected = r == 0 ? LearnOutcome::kShortHistory : LearnOutcome::kApplied;
      ASSERT_EQ(learner.iterate(history).outcome, expected);
    }
  }
  ASSERT_GT((used.front().flat() - used.back().flat()).norm(), 1e-3);

  ls.window = window;
  learner.set_settings(ls);
  ASSERT_TRUE(learner.photograph(history));
  ASSERT_EQ(learner.backpropagate_costs(), LearnOutcome::kApplied);
  learner.compute_gradient();

  const Eigen::VectorXd y0 = Eigen::VectorXd::Zero(spec.size());
  double scale = learner.gradient().flat().lpNorm<Eigen::Infinity>();
  double worst_per_step = 0.0, worst_constant = 0.0;
  const std::vector<Parameters> constant(static_cast<std::size_t>(steps), learner.parameters());
  for (const Entry& e : existing_parameters(spec)) {
    const double fd = fd_gradient(spec, used, y0, traj, window, e.index, 1e-6);
    worst_per_step = std::max(worst_per_step, std::abs(learner.gradient().flat()[e.index] - fd));
    const double fd_constant = fd_gradient(spec, constant, y0, traj, window, e.index, 1e-6);
    worst_constant = std::max(worst_constant, std::abs(learner.gradient().flat()[e.index] - fd_constant));
  }
  EXPECT_LT(worst_per_step, 1e-7 * scale + 1e-9);
  // The constant-parameter assumption would have given a different gradient.
  EXPECT_GT(worst_constant, 1e3 * worst_per_step);
}

TEST(Tdbptt, MissingParameterVersionIsReportedNotGuessed) {
  const NetworkSpec spec = make_spec(1, 2, 1);
  LearnerSettings ls;
  ls.window = 1;
  TdbpttLearner learner(spec, moderate_parameters(spec, 1), ls, 6, /*kept_versions=*/2);
  History history(spec, 6);
  PropagationState s(spec);
  Eigen::VectorXd u = Eigen::VectorXd::Ones(1), e = Eigen::VectorXd::Ones(1);
  for (int r = 0; r < 4; ++r) {
    propagate(spec, learner.parameters(), u, s);
    history.push(s.y_prev, s.f, e, learner.version());
    ASSERT_EQ(learner.iterate(history).outcome, LearnOutcome::kApplied);
  }
  ls.window = 4;  // reaches back to versions 0..3; only 3 and 4 are kept
  learner.set_settings(ls);
  const std::uint64_t before = learner.version();
  EXPECT_EQ(learner.iterate(history).outcome, LearnOutcome::kMissingParameters);
  EXPECT_EQ(learner.version(), before);
  EXPECT_EQ(learner.missing_parameter_steps(), 1u);
}

struct GuardFixture : ::testing::Test {
  NetworkSpec spec = make_spec(2, 2, 1, Activation::kTanh, 0.01);
  History history{spec, 5};
  PropagationState state{spec};

  void fill(const TdbpttLearner& learner, double error) {
    Eigen::VectorXd u = Eigen::VectorXd::Constant(2, 0.5), e = Eigen::VectorXd::Constant(1, error);
    for (int r = 0; r < 5; ++r) {
      propagate(spec, learner.parameters(), u, state);
      history.push(state.y_prev, state.f, e, learner.version());
    }
  }
};

TEST_F(GuardFixture, NonFiniteGradientNeverReachesParameters) {
  LearnerSettings ls;
  ls.window = 5;
  TdbpttLearner learner(spec, moderate_parameters(spec, 4), ls, 5);
  fill(learner, std::numeric_limits<double>::quiet_NaN());
  const Parameters before = learner.parameters();
  const LearnReport r = learner.iterate(history);
  EXPECT_EQ(r.outcome, LearnOutcome::kRejectedNonFinite);
  EXPECT_EQ(learner.rejected_steps(), 1u);
  EXPECT_EQ(learner.parameters(), before);
  EXPECT_EQ(learner.version(), 0u);

  history.clear();
  fill(learner, std::numeric_limits<double>::infinity());
  EXPECT_EQ(learner.iterate(history).outcome, LearnOutcome::kRejectedNonFinite);
  EXPECT_EQ(learner.rejected_steps(), 2u);
  EXPECT_EQ(learner.parameters(), before);
}

TEST_F(GuardFixture, HugeFiniteStepThatOverflowsIsRejected) {
  LearnerSettings ls;
  ls.window = 5;
  ls.eta = 1e308;
  TdbpttLearner learner(spec, moderate_parameters(spec, 4), ls, 5);
  fill(learner, 1e10);
  const Parameters before = learner.parameters();
  EXPECT_EQ(learner.iterate(history).outcome, LearnOutcome::kRejectedNonFinite);
  EXPECT_EQ(learner.parameters(), before);
}

TEST_F(GuardFixture, TimeConstantsStayAtOrAboveDt) {
  LearnerSettings ls;
  ls.window = 5;
  ls.eta = 1e6;  // would drive some T far below dt
  ls.learn_weights = ls.learn_bias = false;
  TdbpttLearner learner(spec, moderate_parameters(spec, 4), ls, 5);
  fill(learner, 50.0);
  const Parameters before = learner.parameters();
  ASSERT_EQ(learner.iterate(history).outcome, LearnOutcome::kApplied);
  const Parameters& after = learner.parameters();
  EXPECT_GE(after.tau().tail(3).minCoeff(), spec.dt);
  EXPECT_EQ(after.tau().tail(3).minCoeff(), spec.dt) << "the clamp was never exercised";
  EXPECT_EQ(after.weights(), before.weights());  // masks respected
  EXPECT_EQ(after.bias(), before.bias());
}

TEST_F(GuardFixture, ClippingBoundsTheStep) {
  LearnerSettings ls;
  ls.window = 5;
  ls.eta = 0.1;
  ls.clip_norm = 1e-3;
  ls.learn_tau = false;
  TdbpttLearner learner(spec, moderate_parameters(spec, 4), ls, 5);
  fill(learner, 10.0);
  const Parameters before = learner.parameters();
  const LearnReport r = learner.iterate(history);
  ASSERT_EQ(r.outcome, LearnOutcome::kApplied);
  EXPECT_TRUE(r.clipped);
  EXPECT_GT(r.grad_norm, 1e-3);
  EXPECT_NEAR((learner.parameters().flat() - before.flat()).norm(), 0.1 * 1e-3, 1e-12);
}

TEST_F(GuardFixture, PlainStepIsEtaTimesGradient) {
  LearnerSettings ls;
  ls.window = 5;
  ls.eta = 0.01;
  TdbpttLearner learner(spec, moderate_parameters(spec, 4), ls, 5);
  fill(learner, 1.0);
  const Parameters before = learner.parameters();
  ASSERT_EQ(learner.iterate(history).outcome, LearnOutcome::kApplied);
  const Eigen::VectorXd expected = before.flat() - 0.01 * learner.gradient().flat();
  EXPECT_LT((learner.parameters().flat() - expected).lpNorm<Eigen::Infinity>(), 1e-15);  // eq. 10
  EXPECT_EQ(learner.version(), 1u);
  EXPECT_EQ(learner.applied_steps(), 1u);
}

TEST(LearnerSettings, RejectsBadValuesAndKeepsTheOldOnes) {
  const NetworkSpec spec = make_spec(1, 1, 1);
  TdbpttLearner learner(spec, moderate_parameters(spec, 1), LearnerSettings{}, 20);
  LearnerSettings bad;
  for (double eta : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    bad = LearnerSettings{};
    bad.eta = eta;
    EXPECT_THROW(learner.set_settings(bad), std::invalid_argument) << eta;
  }
  bad = LearnerSettings{};
  bad.window = 0;
  EXPECT_THROW(learner.set_settings(bad), std::invalid_argument);
  bad.window = 21;
  EXPECT_THROW(learner.set_settings(bad), std::invalid_argument);
  bad = LearnerSettings{};
  bad.clip_norm = -1;
  EXPECT_THROW(learner.set_settings(bad), std::invalid_argument);
  bad = LearnerSettings{};
  bad.tau_max = 0.001;
  EXPECT_THROW(learner.set_settings(bad), std::invalid_argument);
  EXPECT_EQ(learner.settings().eta, 0.001);
  EXPECT_EQ(learner.settings().window, 10);
  EXPECT_THROW(TdbpttLearner(spec, Parameters(5), LearnerSettings{}, 20), std::invalid_argument);
}

TEST(Tdbptt, ShortHistoryDoesNothing) {
  const NetworkSpec spec = make_spec(1, 1, 1);
  TdbpttLearner learner(spec, moderate_parameters(spec, 1), LearnerSettings{}, 10);
  History history(spec, 10);
  EXPECT_EQ(learner.iterate(history).outcome, LearnOutcome::kShortHistory);
  EXPECT_EQ(learner.version(), 0u);
}

}  // namespace
}  // namespace robian
