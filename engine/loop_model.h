// The closed-loop learning mode's model of what the network controls (docs/engine.md,
// "Closed-loop learning"). The network's outputs drive a plant whose measurements come back as
// the network's later inputs; TDBPTT's window then has a second path from an output to the
// cost: through the plant to the later inputs, and from them through the network again.
//
// The model is linear and time-invariant, a finite impulse response per (input, output) pair:
//   d u_i(t + 1 + l) / d y_j(t) = response(i, j * lags + l),   l = 0 .. lags - 1,
// with u_i(t) the input neuron i clamped at step t and y_j(t) the output j produced at step t.
// The window's cost is a quadratic on the inputs, E = sum_t dt sum_i (q_i / 2) u_i(t)^2.
// Only the derivatives come from the model: the forward pass, and so every u, f(x) and y in
// the backward pass, is the measured trajectory (Abbeel, Quigley and Ng, 2006).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>

#include "engine/ctrnn.h"
#include "engine/format.h"

namespace robian {

struct LoopModel {
  int lags = 0;
  Eigen::MatrixXd response;    // inputs x (outputs * lags)
  Eigen::VectorXd input_cost;  // q_i >= 0, one per input

  // Throws std::invalid_argument naming what does not fit the topology or is not finite.
  void validate(const Topology& t) const {
    if (lags < 1 || lags > 10000)
      throw std::invalid_argument(cat("loop model: lags ", lags, ": must be in [1, 10000]"));
    if (response.rows() != t.inputs || response.cols() != static_cast<Eigen::Index>(t.outputs) * lags)
      throw std::invalid_argument(cat("loop model: response is ", response.rows(), " x ", response.cols(),
                                      ", the network needs ", t.inputs, " x ", t.outputs * lags));
    if (input_cost.size() != t.inputs)
      throw std::invalid_argument(
          cat("loop model: ", input_cost.size(), " input costs for ", t.inputs, " inputs"));
    if (!response.allFinite()) throw std::invalid_argument("loop model: the response has a non-finite entry");
    for (int i = 0; i < t.inputs; ++i)
      if (!(input_cost[i] >= 0) || !std::isfinite(input_cost[i]))
        throw std::invalid_argument(
            cat("loop model: input_cost[", i, "] = ", input_cost[i], ": must be >= 0"));
  }
};

}  // namespace robian
