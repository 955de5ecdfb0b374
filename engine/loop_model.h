// The closed-loop learning mode's model of what the network controls (docs/engine.md,
// "Closed-loop learning"). The network's outputs drive a plant whose measurements come back as
// the network's later inputs; TDBPTT's window then has a second path from an output to the
// cost: through the plant to the later inputs, and from them through the network again.
//
// The model is linear and time-invariant, a finite impulse response per (input, output) pair:
//   d u_i(t + 1 + l) / d y_j(t) = response(i, j * lags + l),   l = 0 .. lags - 1,
// with u_i(t) the input neuron i clamped at step t and y_j(t) the output j produced at step t;
// and the same for the loop's cost signals c_k(t), one per output, which need not be inputs
// (the stored state's error slot carries them: History::errors in this mode):
//   d c_k(t + 1 + l) / d y_j(t) = signal_response(k, j * lags + l).
// The window's cost is a quadratic on both,
//   E = sum_t dt [ sum_k (r_k / 2) c_k(t)^2 + sum_i (q_i / 2) u_i(t)^2
//                  + sum_i (kappa / 2) max(0, |u_i(t)| - a_i)^2 ],
// the last term a penalty for an input beyond its limit a_i (an encoder near its stop: what the
// linear model cannot know of the stroke; none when input_limit is empty).
// Only the derivatives come from the model: the forward pass, and so every u, f(x) and y in
// the backward pass, is the measured trajectory (Abbeel, Quigley and Ng, 2006).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>

#include "base/format.h"
#include "engine/ctrnn.h"

namespace robian {

struct LoopModel {
  int lags = 0;
  Eigen::MatrixXd response;         // inputs x (outputs * lags)
  Eigen::MatrixXd signal_response;  // outputs x (outputs * lags)
  Eigen::VectorXd input_cost;       // q_i >= 0, one per input
  Eigen::VectorXd signal_cost;      // r_k >= 0, one per signal
  Eigen::VectorXd input_limit;      // a_i > 0 per input (+inf: none), or empty: no limit term
  double limit_cost = 0.0;          // kappa >= 0

  bool has_limits() const { return input_limit.size() > 0 && limit_cost > 0.0; }
  // The limit term's value (without dt) and derivative for input i at value u.
  double limit_penalty(int i, double u) const {
    const double over = std::abs(u) - input_limit[i];
    return over > 0.0 ? 0.5 * limit_cost * over * over : 0.0;
  }
  double limit_slope(int i, double u) const {
    const double over = std::abs(u) - input_limit[i];
    return over > 0.0 ? std::copysign(limit_cost * over, u) : 0.0;
  }

  // Throws std::invalid_argument naming what does not fit the topology or is not finite.
  void validate(const Topology& t) const {
    if (lags < 1 || lags > 10000)
      throw std::invalid_argument(cat("loop model: lags ", lags, ": must be in [1, 10000]"));
    if (response.rows() != t.inputs || response.cols() != static_cast<Eigen::Index>(t.outputs) * lags)
      throw std::invalid_argument(cat("loop model: response is ", response.rows(), " x ", response.cols(),
                                      ", the network needs ", t.inputs, " x ", t.outputs * lags));
    if (signal_response.rows() != t.outputs || signal_response.cols() != response.cols())
      throw std::invalid_argument(cat("loop model: signal_response is ", signal_response.rows(), " x ",
                                      signal_response.cols(), ", the network needs ", t.outputs, " x ",
                                      t.outputs * lags));
    if (input_cost.size() != t.inputs || signal_cost.size() != t.outputs)
      throw std::invalid_argument(cat("loop model: ", input_cost.size(), " input costs and ",
                                      signal_cost.size(), " signal costs for ", t.inputs, " inputs and ",
                                      t.outputs, " outputs"));
    if (!response.allFinite() || !signal_response.allFinite())
      throw std::invalid_argument("loop model: a response has a non-finite entry");
    auto check = [](const Eigen::VectorXd& cost, const char* what) {
      for (Eigen::Index i = 0; i < cost.size(); ++i)
        if (!(cost[i] >= 0) || !std::isfinite(cost[i]))
          throw std::invalid_argument(cat("loop model: ", what, "[", i, "] = ", cost[i], ": must be >= 0"));
    };
    check(input_cost, "input_cost");
    check(signal_cost, "signal_cost");
    if (input_limit.size() != 0 && input_limit.size() != t.inputs)
      throw std::invalid_argument(cat("loop model: ", input_limit.size(), " input limits for ", t.inputs,
                                      " inputs (none or one each)"));
    for (Eigen::Index i = 0; i < input_limit.size(); ++i)
      if (!(input_limit[i] > 0))
        throw std::invalid_argument(
            cat("loop model: input_limit[", i, "] = ", input_limit[i], ": must be > 0"));
    if (!(limit_cost >= 0) || !std::isfinite(limit_cost))
      throw std::invalid_argument(cat("loop model: limit_cost ", limit_cost, ": must be >= 0"));
  }
};

}  // namespace robian
