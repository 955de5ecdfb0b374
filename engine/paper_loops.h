// A direct transcription of the paper's loops: eq. 6-8 for propagation and eq. 12-16 for one
// learning iteration, over plain arrays, with one constant parameter set along the window and
// f'(x) re-evaluated from stored input sums, as the paper's C code would do it.
//
// Not used by the engine. Tests cross-check the vectorised engine against it, and the
// benchmarks measure the engine next to it.
#pragma once

#include <vector>

#include "engine/ctrnn.h"

namespace robian {

class PaperLoopsCtrnn {
 public:
  PaperLoopsCtrnn(const NetworkSpec& spec, const Parameters& parameters, int window);

  // One propagation step (eq. 6-8) with the inputs clamped; errors are those injected for the
  // outputs this step produces. The newest `window` steps are kept.
  void step(const double* inputs, const double* errors);
  // Gradient over the kept steps (eq. 12-16), into gradient() and loss(). Needs `window` steps.
  void compute_gradient();
  // compute_gradient(), then eq. 10 with the given learning step, T_j kept >= dt.
  void learn(double eta);

  const std::vector<double>& outputs() const { return y_; }
  const Parameters& gradient() const { return gradient_; }
  double loss() const { return loss_; }
  int stored() const { return stored_; }

 private:
  double f(double x) const;
  double fprime(double x) const;

  NetworkSpec spec_;
  Parameters p_;
  int window_;
  int n_, k_;
  std::vector<double> y_;       // current outputs y_j(t)
  std::vector<double> y_prev_;  // [slot][i]: y_i(tau - dt), inputs clamped
  std::vector<double> x_;       // [slot][j]: x_j(tau - dt)
  std::vector<double> e_;       // [slot][j]: e_j(tau), outputs only meaningful
  std::vector<double> z_;       // [slot][j]: Z_j(tau)
  int newest_ = -1, stored_ = 0;
  Parameters gradient_;
  double loss_ = 0.0;
};

}  // namespace robian
