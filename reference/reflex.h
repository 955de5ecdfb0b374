// The reflex reference: the best causal controller that sees only what the network sees and
// acts only through what it acts through, computed, with a certificate (issue 10).
//
// What it sees: once per propagation period, the period's mean sensor forces (and the encoder
// positions); what it does: send each board one target per period. Its class, per axis:
//   u_k = sum_f sum_{j < L_f} q_fj phi_f(k - j),   phi_f = a fixed causal feature of the d's,
//   d_k = F_k - F^model_k,
// where F_k is the period's mean force and F^model_k what the loop's model (plant/linear_loop.h)
// predicts from the targets already sent: an internal-model (Youla) parametrisation. The
// features (ReflexOptions): d itself, d clamped, d's recent impulse clamped (amplitude- and
// momentum-dependent laws), each with L = memory_s / period taps; and a bank of admittance
// laws driven by d (long memory, one tap each), so that every law of the bank is in the class.
// In the linear loop d_k is exactly minus the period's mean push whatever the controller
// does, so the features are fixed signals and the closed loop's force F = -P + G * u is affine
// in q: the cost
//   J(q) = sum_n F_n^2 h   (every physics step of the learning schedule)
// is a convex quadratic, and the limits (stroke, targets within the stroke, the motor's
// force, speed and torque-speed curve, plant/torso_config.h, each kept to limit_fraction)
// are linear rows at every step. The programme is solved by Ipopt on a growing set of rows
// (the rows the current filter exceeds are added until none is) and certified: the filter is
// within every row of the whole schedule, and its cost is within 0.1 % (relative) of a lower bound from
// weak duality valid for every filter of the class within the limits. No causal controller of
// this class does better on the learning schedule. The filter is then run, unchanged,
// closed-loop on the ODE torso over the steering schedule, like none and the oracle.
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

// An admittance law: the mass made to follow a virtual mass-damper-spring driven by the
// estimated push, M x'' + B x' + K x = P_hat, integrated once per period (semi-implicit Euler).
struct Admittance {
  double mass_kg = 2.0, damping_Ns_per_m = 20.0, stiffness_N_per_m = 100.0;
};

struct ReflexOptions {
  double memory_s = 0.5;  // L = memory_s / period taps for each short-memory feature
  // Short-memory features, besides d itself: d clamped to each level (a large gain for small
  // pushes that saturates for large ones) ...
  std::vector<double> saturations_N;
  // ... and d's impulse over the last impulse_window_s, clamped to each level (laws that
  // absorb a push until it has given the mass so much momentum, then stop).
  std::vector<double> impulse_levels_Ns{0.25, 0.5, 1.0};
  double impulse_window_s = 0.5;
  // Long-memory features, one tap each: d summed over successive blocks of tail_block_s from
  // memory_s back to memory_s + tail_s (a FIR tail with piecewise-constant taps: slow returns
  // to neutral with few coefficients) ...
  double tail_s = 0.0, tail_block_s = 0.1;
  // ... and the target each admittance law would send. None by
  // default: fitted on one schedule, a bank of them overfits its timing and drives the masses
  // into their stops on the next (docs/plant.md, "The reflex's class").
  std::vector<Admittance> admittances;
  double period_s = 0.01;        // the propagation period: one mean force in, one target out
  double limit_fraction = 0.85;  // design within this fraction of every limit (<= 1)
  void validate() const;         // throws std::invalid_argument naming the field

  // M in {2, 6} kg x B in {10, 40} N s/m x K in {10, 50, 200} N/m: the bank room_study tries.
  static std::vector<Admittance> admittance_bank();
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
  std::array<std::vector<double>, 3> taps;  // q_fj per axis, feature-major (m per N, per N s or per m)
  std::array<ReflexCertificate, 3> certificate;
  bool certified() const;
};

// The class's features: short-memory ones first (d, the saturations, the impulses), then the
// admittance bank, then the tail blocks; and each one's number of taps.
int reflex_features(const ReflexOptions& options);
int reflex_taps(const ReflexOptions& options, int feature);

// The features as a causal filter: push() takes the period's estimate d and writes every
// feature's new value. Allocation-free after construction.
class ReflexFeatures {
 public:
  ReflexFeatures() = default;
  explicit ReflexFeatures(const ReflexOptions& options);
  void reset();
  void push(double d, double* out);

 private:
  ReflexOptions options_;
  std::vector<double> window_;  // the impulse window's estimates, a ring
  std::vector<double> x_, v_;   // the admittance bank's states
  int memory_ = 0, block_ = 1, blocks_ = 0;
  std::vector<double> sums_;  // running sums of d, a ring as long as memory and tail
  double impulse_ = 0.0;
  std::uint64_t count_ = 0;
};

// Fits the filter on a push schedule of `length_s` seconds from rest (the learning stage's):
// throws std::invalid_argument for bad options or a period that is not a whole number of
// physics steps.
ReflexDesign design_reflex(const TorsoConfig& torso, const std::vector<Push>& pushes, double length_s,
                           const ReflexOptions& options);

// What the reactive references act on, once per propagation period: the period's mean force
// less what the loop's model predicts from the targets already sent. In the linear loop
// this is exactly minus the period's mean push, whatever the controller does (the internal
// model's point); the model has the motor's curve and the stops, so that the estimate stays
// right when the plant saturates (the internal model's anti-windup). observe() is called at every physics
// step with that step's measurement and returns true at a period tick, with the estimate in d; sent() then
// gives the targets the plant gets for the step. The model takes the step when its measurement comes,
// with the targets the measurement says the boards applied where it knows them (Measurement::applied),
// else with those sent: a target that missed its tick is not then read as a push (one missed tick made
// the reflex answer with +-60-70 N, docs/experiment.md, "Glitches in lockstep"). Allocation-free.
class PushEstimator {
 public:
  PushEstimator(const TorsoConfig& torso, int steps_per_period);
  void reset();
  bool observe(const Measurement& m, std::array<double, 3>& d);
  void sent(const Command& c);

 private:
  PushModel model_;
  Command sent_;             // the targets sent for the step under way
  bool sent_valid_ = false;  // (none before the first step)
  std::array<double, 3> sum_force_{};
  int count_ = 0, steps_ = 10;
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
  struct AxisState {
    std::vector<double> taps, phi, now;  // phi: each feature's last values, rings; now: the newest
    ReflexFeatures bank;
  };
  PushEstimator estimator_;
  std::array<AxisState, 3> axes_;
  ReflexOptions options_;
  std::vector<int> taps_of_, offset_;  // per feature: taps, and where its taps start
  std::array<double, 3> stroke_{};
  Command command_;
  std::uint64_t period_index_ = 0;
};

// A hand-built family the reflex is tested against: an admittance law per axis (target = the
// virtual mass's position), targets clamped to the stroke. The same integration as the
// reflex's admittance features, so that each law of the bank is a member of the reflex's class.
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
