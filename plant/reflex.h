// The reflex reference: the best causal controller that sees only what the network sees and
// acts only through what it acts through, computed, with a certificate (issue 10).
//
// What it sees: once per propagation period, the period's mean sensor forces (and the encoder
// positions); what it does: send each board one target per period. Its class: per axis,
//   u_k = sum_{j<L} q_j d_{k-j},   d_k = F_k - F^model_k,
// where F_k is the period's mean force and F^model_k what the linearised loop
// (plant/linear_loop.h) predicts from the targets already sent: an internal-model (Youla)
// parametrisation. The plant is stable, so every stabilising linear feedback from the forces
// and positions is of this form for some stable Q; here Q is any FIR filter of L taps (the last
// memory_s seconds). In the linear loop d_k is exactly minus the period's mean push, so the
// closed loop's force F = -P + G * (q * d) is affine in q: the cost
//   J(q) = sum_n F_n^2 h   (every physics step of the learning schedule)
// is a convex quadratic, and the limits (stroke, targets within the stroke, the motor's
// force, speed and torque-speed curve, plant/torso_config.h) are linear rows at every step.
// The programme is solved by Ipopt on a growing set of rows (the rows the current filter
// exceeds are added until none is) and certified: the filter is within every row of the whole
// schedule, and its cost is within 1e-6 of a lower bound from weak duality valid for every
// filter of the class that stays within the limits. No linear causal controller of this class
// does better on the learning schedule. The filter is then run, unchanged, closed-loop on the
// ODE torso over the steering schedule, like none and the oracle.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "plant/linear_loop.h"
#include "plant/plant.h"
#include "plant/pushes.h"
#include "plant/torso_config.h"

namespace robian {

struct ReflexOptions {
  double memory_s = 1.0;  // L = memory_s / period taps per feature (at least 0.5 s)
  // The feature bank: phi_0(d) = d, and phi_i(d) = d clamped to +-saturations_N[i-1]. With
  // more than d alone the class holds amplitude-dependent laws (a large gain for small
  // pushes that saturates for large ones) and the closed loop stays affine in the taps.
  std::vector<double> saturations_N;
  // ... and phi(d) = the impulse of d over the last impulse_window_s, clamped to each level:
  // laws that absorb a push until it has given the mass so much momentum, then stop.
  std::vector<double> impulse_levels_Ns{0.25, 0.5, 1.0};
  double impulse_window_s = 0.5;
  double period_s = 0.01;       // the propagation period: one mean force in, one target out
  double limit_fraction = 1.0;  // design within this fraction of every limit (<= 1)
  void validate() const;        // throws std::invalid_argument naming the field
};

struct ReflexCertificate {       // one axis
  double cost = 0.0;             // J of the filter on the learning schedule, N^2 s
  double lower_bound = 0.0;      // no filter of the class within the limits has a lower J
  double none_cost = 0.0;        // J with the masses held (q = 0)
  double primal_residual = 0.0;  // largest excess over a limit, as a fraction of that limit
  int rows = 0;                  // rows the programme ended with (of all the schedule's)
  int rounds = 0, iterations = 0;
  std::string status;  // the last solver status
  bool certified() const;
};

struct ReflexDesign {
  ReflexOptions options;
  int steps_per_period = 10;
  std::array<std::vector<double>, 3> taps;  // q_{f j} per axis, f-major, m per N
  std::array<ReflexCertificate, 3> certificate;
  bool certified() const;
};

int reflex_features(const ReflexOptions& options);
double reflex_feature(const ReflexOptions& options, int feature, double d, double impulse);

// Fits the filter on a push schedule of `length_s` seconds from rest (the learning stage's):
// throws std::invalid_argument for bad options or a period that is not a whole number of
// physics steps.
ReflexDesign design_reflex(const TorsoConfig& torso, const std::vector<Push>& pushes, double length_s,
                           const ReflexOptions& options);

// What the reactive references act on, once per propagation period: the period's mean force
// less what the linearised loop predicts from the targets already sent. In the linear loop
// this is exactly minus the period's mean push, whatever the controller does (the internal
// model's point). observe() is called at every physics step with that step's measurement and
// returns true at a period tick, with the estimate in d; sent() then gives the targets the
// plant gets for the step. Allocation-free.
class PushEstimator {
 public:
  PushEstimator(const TorsoConfig& torso, int steps_per_period);
  void reset();
  bool observe(const Measurement& m, std::array<double, 3>& d);
  void sent(const Command& c);

 private:
  std::array<LinearAxisLoop, 3> model_;
  std::array<double, 3> sum_force_{}, sum_model_{};
  int count_ = 0, count_model_ = 0, steps_ = 10;
  std::uint64_t calls_ = 0;
  double weight_N_ = 0.0;
};

// The programme's cost J (N^2 s) and largest excess over a limit (a fraction of that limit) of
// any filter of the class on one axis, from the same linear loop the design uses: what the
// design minimises, for tests and studies. Throws std::invalid_argument on a wrong tap count.
struct ReflexEvaluation {
  double cost = 0.0, max_excess = 0.0;
};
ReflexEvaluation evaluate_reflex_filter(const TorsoConfig& torso, const std::vector<Push>& pushes,
                                        double length_s, const ReflexOptions& options, int axis,
                                        const std::vector<double>& taps);

// The designed filter as a controller. command() is called at every physics step with that
// step's measurement, like the network's Measure task; a new target is computed once per
// period, on the period's estimate. Allocation-free after construction.
class ReflexController {
 public:
  ReflexController(const TorsoConfig& torso, const ReflexDesign& design);
  void reset();
  Command command(const Measurement& m);

 private:
  struct Axis {
    std::vector<double> taps, d, phi;  // d: the estimates of the impulse window; phi: features, rings
    double impulse = 0.0;
  };
  PushEstimator estimator_;
  std::array<Axis, 3> axes_;
  ReflexOptions options_;
  int features_ = 1;
  std::array<double, 3> stroke_{};
  Command command_;
  std::uint64_t period_index_ = 0;
};

// A hand-built family the reflex is tested against: an admittance law per axis, the mass
// made to follow a virtual mass-damper-spring driven by the estimated push,
//   M x'' + B x' + K x = P_hat,   target = x,
// integrated once per period (semi-implicit Euler), targets clamped to the stroke.
struct Admittance {
  double mass_kg = 2.0, damping_Ns_per_m = 20.0, stiffness_N_per_m = 100.0;
};
class AdmittanceController {
 public:
  AdmittanceController(const TorsoConfig& torso, int steps_per_period, const std::array<Admittance, 3>& laws);
  Command command(const Measurement& m);

 private:
  PushEstimator estimator_;
  std::array<Admittance, 3> laws_;
  std::array<double, 3> x_{}, v_{}, stroke_{};
  double period_s_ = 0.01;
  Command command_;
};

}  // namespace robian
