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
  double memory_s = 1.0;        // L = memory_s / period taps (at least 0.5 s in the issue)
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
  std::array<std::vector<double>, 3> taps;  // q_j per axis, m per N
  std::array<ReflexCertificate, 3> certificate;
  bool certified() const;
};

// Fits the filter on a push schedule of `length_s` seconds from rest (the learning stage's):
// throws std::invalid_argument for bad options or a period that is not a whole number of
// physics steps.
ReflexDesign design_reflex(const TorsoConfig& torso, const std::vector<Push>& pushes, double length_s,
                           const ReflexOptions& options);

// The designed filter as a controller. command() is called at every physics step with that
// step's measurement, like the network's Measure task; a new target is computed once per
// period, on the period's mean force. Allocation-free after construction.
class ReflexController {
 public:
  ReflexController(const TorsoConfig& torso, const ReflexDesign& design);
  void reset();
  Command command(const Measurement& m);

 private:
  struct Axis {
    LinearAxisLoop model;
    std::vector<double> taps, d;  // d: the last L estimates, a ring
    double sum_force = 0.0, sum_model = 0.0, target = 0.0, stroke = 0.0;
    int count = 0, count_model = 0;
  };
  std::array<Axis, 3> axes_;
  double weight_N_ = 0.0;
  int steps_ = 10;
  std::uint64_t calls_ = 0, period_index_ = 0;
};

}  // namespace robian
