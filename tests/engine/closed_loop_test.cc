// The closed-loop learning mode's gradient (engine/loop_model.h) against central finite
// differences of the closed-loop windowed cost, on a loop whose model is exact.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <tuple>
#include <vector>

#include "engine/history.h"
#include "engine/loop_model.h"
#include "engine/tdbptt.h"
#include "tests/engine/test_networks.h"

namespace robian {
namespace {

// A random stable FIR loop: every output moves every input with a decaying response.
LoopModel random_loop(const Topology& t, int lags, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  LoopModel m;
  m.lags = lags;
  m.response.resize(t.inputs, t.outputs * lags);
  for (int i = 0; i < t.inputs; ++i)
    for (int j = 0; j < t.outputs; ++j)
      for (int l = 0; l < lags; ++l) m.response(i, j * lags + l) = 0.6 * u(rng) * std::exp(-0.3 * l);
  m.signal_response.resize(t.outputs, t.outputs * lags);
  for (int k = 0; k < t.outputs; ++k)
    for (int j = 0; j < t.outputs; ++j)
      for (int l = 0; l < lags; ++l) m.signal_response(k, j * lags + l) = 0.8 * u(rng) * std::exp(-0.2 * l);
  m.input_cost.resize(t.inputs);
  for (int i = 0; i < t.inputs; ++i) m.input_cost[i] = 0.5 + 0.5 * (i % 2);
  m.signal_cost.resize(t.outputs);
  for (int k = 0; k < t.outputs; ++k) m.signal_cost[k] = 1.0 + k;
  return m;
}

// The loop simulated exactly: the inputs and the cost signals at step t are a disturbance plus
// the model's response to the outputs produced inside the photograph (those before it are in the
// disturbance, held constant). The first `credited` steps run the network with p; after them
// the outputs are `replayed` (what the reference run produced): the learner's lags, whose
// outputs it does not credit. Returns E; with `history`, stores every step and the outputs.
double closed_loop_cost(const NetworkSpec& spec, const Parameters& p, const LoopModel& model,
                        const Eigen::VectorXd& y0, const Eigen::MatrixXd& disturbance, int credited,
                        Eigen::MatrixXd& replayed, History* history) {
  const Topology& t = spec.topology;
  const int steps = static_cast<int>(disturbance.cols());
  PropagationState s(spec);
  s.y = y0;
  Eigen::MatrixXd outputs = Eigen::MatrixXd::Zero(t.outputs, steps);
  double cost = 0.0;
  for (int r = 0; r < steps; ++r) {
    Eigen::VectorXd u = disturbance.col(r).head(t.inputs);
    Eigen::VectorXd c = disturbance.col(r).tail(t.outputs);
    for (int l = 0; l < model.lags && r - 1 - l >= 0; ++l)
      for (int j = 0; j < t.outputs; ++j) {
        u += model.response.col(j * model.lags + l) * outputs(j, r - 1 - l);
        c += model.signal_response.col(j * model.lags + l) * outputs(j, r - 1 - l);
      }
    cost += spec.dt * 0.5 * (model.input_cost.array() * u.array().square()).sum();
    cost += spec.dt * 0.5 * (model.signal_cost.array() * c.array().square()).sum();
    propagate(spec, p, u, s);
    outputs.col(r) = r < credited || history ? Eigen::VectorXd(s.y.tail(t.outputs)) : replayed.col(r);
    if (history) history->push(s.y_prev, s.f, c, 0);
  }
  if (history) replayed = outputs;
  return cost;
}

using LoopCase = std::tuple<int, int, Activation>;  // window, lags, activation
class ClosedLoopGradient : public ::testing::TestWithParam<LoopCase> {};

TEST_P(ClosedLoopGradient, MatchesFiniteDifferencesForEveryParameterKind) {
  const auto [window, lags, activation] = GetParam();
  const NetworkSpec spec = testing::make_spec(6, 5, 3, activation, 0.02);
  const Topology& t = spec.topology;
  const Parameters p = testing::moderate_parameters(spec, 3 + window);
  const LoopModel model = random_loop(t, lags, 17);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int steps = window + lags;
  Eigen::MatrixXd disturbance(t.inputs + t.outputs, steps);
  for (int r = 0; r < steps; ++r)
    for (int i = 0; i < t.inputs + t.outputs; ++i)
      disturbance(i, r) = 0.8 * std::sin(0.25 * r + i) + 0.1 * u(rng);
  Eigen::VectorXd y0 = Eigen::VectorXd::Zero(spec.size());
  for (int i = t.inputs; i < spec.size(); ++i) y0[i] = 0.3 * u(rng);

  History history(spec, steps);
  Eigen::MatrixXd replayed;
  const double cost = closed_loop_cost(spec, p, model, y0, disturbance, window, replayed, &history);
  LearnerSettings settings;
  settings.window = window;
  TdbpttLearner learner(spec, p, settings, window);
  learner.set_loop_model(model);
  ASSERT_TRUE(learner.photograph(history));
  ASSERT_EQ(learner.backpropagate_costs(), LearnOutcome::kApplied);
  learner.compute_gradient();
  EXPECT_NEAR(learner.loss(), cost, 1e-12 * cost);

  const Parameters& g = learner.gradient();
  const int n = spec.size();
  std::vector<std::pair<Eigen::Index, std::string>> entries;
  for (int j = t.inputs; j < n; ++j)
    for (int i = 0; i < n; ++i)
      entries.push_back({j * n + i, "w[" + std::to_string(i) + "][" + std::to_string(j) + "]"});
  for (int j = t.inputs; j < n; ++j) entries.push_back({n * n + j, "b[" + std::to_string(j) + "]"});
  for (int j = t.inputs; j < n; ++j) entries.push_back({n * n + n + j, "T[" + std::to_string(j) + "]"});
  double scale = 0.0;
  for (const auto& [index, name] : entries) scale = std::max(scale, std::abs(g.flat()[index]));
  ASSERT_GT(scale, 1e-6);
  const double h = 1e-6;
  for (const auto& [index, name] : entries) {
    Parameters plus = p, minus = p;
    plus.flat()[index] += h;
    minus.flat()[index] -= h;
    const double fd = (closed_loop_cost(spec, plus, model, y0, disturbance, window, replayed, nullptr) -
                       closed_loop_cost(spec, minus, model, y0, disturbance, window, replayed, nullptr)) /
                      (2 * h);
    EXPECT_NEAR(g.flat()[index], fd, 1e-7 * scale + 1e-10) << name;
  }
}

INSTANTIATE_TEST_SUITE_P(Loops, ClosedLoopGradient,
                         ::testing::Values(LoopCase{12, 1, Activation::kTanh},
                                           LoopCase{30, 8, Activation::kTanh},
                                           LoopCase{30, 8, Activation::kLogistic},
                                           LoopCase{40, 60, Activation::kTanh}));

// The open-loop part is not lost: without any plant path (a zero response), the gradient is
// that of the inputs' cost alone, which the network's parameters cannot change.
TEST(ClosedLoop, ZeroResponseGivesZeroGradient) {
  const NetworkSpec spec = testing::make_spec(6, 5, 3);
  const Parameters p = testing::moderate_parameters(spec, 1);
  LoopModel model = random_loop(spec.topology, 4, 1);
  model.response.setZero();
  model.signal_response.setZero();
  Eigen::MatrixXd disturbance = Eigen::MatrixXd::Constant(9, 24, 0.5);
  History history(spec, 24);
  Eigen::MatrixXd replayed;
  closed_loop_cost(spec, p, model, Eigen::VectorXd::Zero(spec.size()), disturbance, 20, replayed, &history);
  LearnerSettings settings;
  settings.window = 20;
  TdbpttLearner learner(spec, p, settings, 20);
  learner.set_loop_model(model);
  ASSERT_TRUE(learner.photograph(history));
  ASSERT_EQ(learner.backpropagate_costs(), LearnOutcome::kApplied);
  learner.compute_gradient();
  EXPECT_EQ(learner.gradient().flat().norm(), 0.0);
  EXPECT_GT(learner.loss(), 0.0);
}

TEST(ClosedLoop, AModelThatDoesNotFitIsRefusedAndChangesNothing) {
  const NetworkSpec spec = testing::make_spec(6, 5, 3);
  TdbpttLearner learner(spec, testing::moderate_parameters(spec, 1), LearnerSettings{}, 10);
  LoopModel bad = random_loop(spec.topology, 4, 1);
  bad.response.resize(6, 11);
  EXPECT_THROW(learner.set_loop_model(bad), std::invalid_argument);
  EXPECT_FALSE(learner.closed_loop());
  LoopModel nan = random_loop(spec.topology, 4, 1);
  nan.response(2, 3) = std::nan("");
  EXPECT_THROW(learner.set_loop_model(nan), std::invalid_argument);
  LoopModel negative = random_loop(spec.topology, 4, 1);
  negative.input_cost[0] = -1.0;
  EXPECT_THROW(learner.set_loop_model(negative), std::invalid_argument);
  LoopModel signals = random_loop(spec.topology, 4, 1);
  signals.signal_response.resize(2, 12);
  EXPECT_THROW(learner.set_loop_model(signals), std::invalid_argument);
  LoopModel signal_cost = random_loop(spec.topology, 4, 1);
  signal_cost.signal_cost[2] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(learner.set_loop_model(signal_cost), std::invalid_argument);
  LoopModel no_lags = random_loop(spec.topology, 4, 1);
  no_lags.lags = 0;
  EXPECT_THROW(learner.set_loop_model(no_lags), std::invalid_argument);
  EXPECT_FALSE(learner.closed_loop());
}

}  // namespace
}  // namespace robian
