// Small networks and trajectories shared by the engine tests, and a finite-difference
// reference for the window cost.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "engine/ctrnn.h"
#include "engine/trajectory.h"

namespace robian::testing {

inline NetworkSpec make_spec(int inputs, int hidden, int outputs, Activation a = Activation::kTanh,
                             double dt = 0.01) {
  NetworkSpec spec;
  spec.topology = {inputs, hidden, outputs};
  spec.activation = a;
  spec.dt = dt;
  return spec;
}

// Moderate weights keep neurons out of saturation so that every gradient entry matters.
inline Parameters moderate_parameters(const NetworkSpec& spec, std::uint64_t seed) {
  InitRanges r;
  r.weight_min = -1.5;
  r.weight_max = 1.5;
  r.tau_max = 0.2;
  Parameters p = initial_parameters(spec, r, seed);
  return p;
}

inline Trajectory smooth_trajectory(const NetworkSpec& spec, int steps, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 6.28), amp(0.2, 1.0);
  const Topology& t = spec.topology;
  Trajectory traj;
  traj.inputs.resize(steps, t.inputs);
  traj.errors.resize(steps, t.outputs);
  for (int c = 0; c < t.inputs; ++c) {
    const double a = amp(rng), ph = phase(rng);
    for (int r = 0; r < steps; ++r) traj.inputs(r, c) = a * std::sin(0.3 * r + ph);
  }
  for (int c = 0; c < t.outputs; ++c) {
    const double a = amp(rng), ph = phase(rng);
    for (int r = 0; r < steps; ++r) traj.errors(r, c) = a * std::cos(0.2 * r + ph);
  }
  return traj;
}

// E = sum over the last `window` rows of dt * e . y_out, the state before the window held
// constant: the rows before it are replayed with base[r], the window with params[r].
inline double window_cost(const NetworkSpec& spec, const std::vector<Parameters>& base,
                          const std::vector<Parameters>& params, const Eigen::VectorXd& initial,
                          const Trajectory& traj, int window) {
  PropagationState s(spec);
  s.y = initial;
  const int first_window_row = traj.steps() - window;
  const int m = spec.topology.outputs;
  double cost = 0.0;
  Eigen::VectorXd u(spec.topology.inputs);
  for (int r = 0; r < traj.steps(); ++r) {
    if (u.size() > 0) u = traj.inputs.row(r).transpose();  // (a row of an empty matrix is UB in Eigen)
    propagate(spec, r < first_window_row ? base[r] : params[r], u, s);
    if (r >= first_window_row) cost += spec.dt * traj.errors.row(r).dot(s.y.tail(m));
  }
  return cost;
}

// Central finite difference of window_cost with respect to entry q of the flat parameter
// vector, perturbed by the same amount in every step's set.
inline double fd_gradient(const NetworkSpec& spec, const std::vector<Parameters>& params,
                          const Eigen::VectorXd& initial, const Trajectory& traj, int window, Eigen::Index q,
                          double h) {
  std::vector<Parameters> plus = params, minus = params;
  for (auto& p : plus) p.flat()[q] += h;
  for (auto& p : minus) p.flat()[q] -= h;
  return (window_cost(spec, params, plus, initial, traj, window) -
          window_cost(spec, params, minus, initial, traj, window)) /
         (2.0 * h);
}

}  // namespace robian::testing
