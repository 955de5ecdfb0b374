#include "engine/ctrnn.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/engine/test_networks.h"

namespace robian {
namespace {

// 1 input, 1 hidden, 1 output; dt = 0.1, T = (-, 0.2, 0.5) so S = (-, 0.5, 0.2).
struct HandNetwork {
  NetworkSpec spec = testing::make_spec(1, 1, 1, Activation::kTanh, 0.1);
  Parameters p{3};
  HandNetwork() {
    auto w = p.weights();
    w(0, 1) = 0.5;               // input -> hidden
    w(1, 1) = 0.2;               // hidden self-connection
    w(2, 1) = 0.3;               // output -> hidden
    w(0, 2) = 0.1;               // input -> output
    w(1, 2) = -1.0;              // hidden -> output
    w(1, 0) = 99.0;              // into the input neuron: does not exist, must be ignored
    p.bias() << 7.0, 0.1, -0.2;  // input bias ignored
    p.tau() << 0.1, 0.2, 0.5;
  }
};

TEST(Propagate, TanhMatchesHandComputedSteps) {
  HandNetwork net;
  PropagationState s(net.spec);
  Eigen::VectorXd u(1);

  u << 1.0;
  propagate(net.spec, net.p, u, s);
  // x_h = 0.5*1 + 0.1 = 0.6, x_o = 0.1*1 - 0.2 = -0.1 (eq. 6)
  // y_h = 0.5 tanh(0.6), y_o = 0.2 tanh(-0.1)        (eq. 8, y(0) = 0)
  EXPECT_DOUBLE_EQ(s.y[0], 1.0);
  EXPECT_NEAR(s.y[1], 0.26852478349901765, 1e-15);
  EXPECT_NEAR(s.y[2], -0.019933598924991164, 1e-15);
  EXPECT_NEAR(s.f[0], std::tanh(0.6), 1e-15);

  u << -0.5;
  propagate(net.spec, net.p, u, s);
  // x_h = 0.5*(-0.5) + 0.2*y_h + 0.3*y_o + 0.1 = -0.10227512297769384
  // x_o = 0.1*(-0.5) - y_h - 0.2 = -0.5185247834990176
  EXPECT_NEAR(s.y[1], 0.08330239042518767, 1e-15);
  EXPECT_NEAR(s.y[2], -0.11125900593731546, 1e-15);
  EXPECT_DOUBLE_EQ(s.y_prev[0], -0.5);  // the clamped input is what eq. 6 summed
  EXPECT_NEAR(s.y_prev[1], 0.26852478349901765, 1e-15);
}

TEST(Propagate, LogisticMatchesHandComputedSteps) {
  HandNetwork net;
  net.spec.activation = Activation::kLogistic;
  PropagationState s(net.spec);
  Eigen::VectorXd u(1);
  u << 1.0;
  propagate(net.spec, net.p, u, s);
  EXPECT_NEAR(s.y[1], 0.3228281531128977, 1e-15);
  EXPECT_NEAR(s.y[2], 0.09500416250421201, 1e-15);
  u << -0.5;
  propagate(net.spec, net.p, u, s);
  EXPECT_NEAR(s.y[1], 0.4042993581666571, 1e-15);
  EXPECT_NEAR(s.y[2], 0.14812022994645377, 1e-15);
}

TEST(Propagate, TimeConstantEqualToDtMakesNeuronStatic) {
  HandNetwork net;
  net.p.tau() << 0.1, 0.1, 0.1;  // S = 1: y = f(x), no memory of y(t)
  PropagationState s(net.spec);
  s.y << 0.0, 0.9, -0.9;
  Eigen::VectorXd u(1);
  u << 1.0;
  propagate(net.spec, net.p, u, s);
  EXPECT_NEAR(s.y[1], std::tanh(0.5 + 0.2 * 0.9 + 0.3 * -0.9 + 0.1), 1e-15);
}

TEST(Initialisation, FollowsTableThreeRangesAndIsReproducible) {
  const NetworkSpec spec;  // the 6-5-3 network of §6.1
  ASSERT_EQ(spec.size(), 14);
  const Parameters a = initial_parameters(spec, InitRanges{}, 42);
  const Parameters b = initial_parameters(spec, InitRanges{}, 42);
  const Parameters c = initial_parameters(spec, InitRanges{}, 43);
  EXPECT_EQ(a, b);
  EXPECT_FALSE(a == c);
  const int k = spec.topology.inputs;
  for (int j = 0; j < spec.size(); ++j) {
    for (int i = 0; i < spec.size(); ++i) {
      const double w = a.weights()(i, j);
      if (j < k)
        EXPECT_EQ(w, 0.0);
      else {
        EXPECT_GE(w, -5.0);
        EXPECT_LE(w, 5.0);
      }
    }
    if (j >= k) {
      EXPECT_GT(a.tau()[j], spec.dt);
      EXPECT_LE(a.tau()[j], 1.0);
      EXPECT_GE(a.bias()[j], -1.0);
      EXPECT_LE(a.bias()[j], 1.0);
    }
  }
  // The draws spread over the range rather than sitting in one corner.
  const auto wd = a.weights().rightCols(spec.topology.driven());
  EXPECT_LT(wd.minCoeff(), -3.0);
  EXPECT_GT(wd.maxCoeff(), 3.0);
  EXPECT_NO_THROW(validate_parameters(spec, a));
}

TEST(Initialisation, SeedMapsToTheSameValuesOnEveryPlatform) {
  // Pinned draws: the mapping from seed to parameters is our own (not the standard library's
  // distributions), so these hold on every compiler and library.
  const Parameters p = initial_parameters(NetworkSpec{}, InitRanges{}, 1);
  EXPECT_EQ(p.weights()(0, 6), -3.661233559874674);
  EXPECT_EQ(p.weights()(1, 6), -3.6359296363380276);
  EXPECT_EQ(p.weights()(2, 7), -2.0813533947277763);
}

TEST(Validation, RejectsBadSpecAndRanges) {
  NetworkSpec spec;
  spec.dt = 0.0;
  EXPECT_THROW(spec.validate(), std::invalid_argument);
  spec.dt = std::nan("");
  EXPECT_THROW(spec.validate(), std::invalid_argument);
  spec = NetworkSpec{};
  spec.topology.outputs = 0;
  EXPECT_THROW(spec.validate(), std::invalid_argument);
  spec = NetworkSpec{};
  spec.topology.hidden = -1;
  EXPECT_THROW(spec.validate(), std::invalid_argument);

  InitRanges r;
  r.tau_max = 0.005;  // below dt
  EXPECT_THROW(initial_parameters(NetworkSpec{}, r, 1), std::invalid_argument);
  r = InitRanges{};
  r.weight_min = 6.0;
  EXPECT_THROW(initial_parameters(NetworkSpec{}, r, 1), std::invalid_argument);
}

TEST(Validation, NamesTheOffendingParameter) {
  const NetworkSpec spec;
  Parameters p = initial_parameters(spec, InitRanges{}, 3);
  p.tau()[9] = 0.001;
  try {
    validate_parameters(spec, p);
    FAIL() << "tau below dt accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tau[9]"), std::string::npos) << e.what();
  }
  p = initial_parameters(spec, InitRanges{}, 3);
  p.weights()(2, 11) = std::nan("");
  try {
    validate_parameters(spec, p);
    FAIL() << "NaN weight accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("weights[2][11]"), std::string::npos) << e.what();
  }
}

TEST(Activation, ParsesNamesAndRejectsOthers) {
  EXPECT_EQ(parse_activation("tanh"), Activation::kTanh);
  EXPECT_EQ(parse_activation("logistic"), Activation::kLogistic);
  EXPECT_EQ(parse_activation("sigmoid"), Activation::kLogistic);
  EXPECT_THROW(parse_activation("relu"), std::invalid_argument);
}

}  // namespace
}  // namespace robian
