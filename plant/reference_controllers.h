// The two reference controllers every learned controller is measured against (issue: plant).
//
//   NeutralController  "none": the masses held at neutral.
//   OracleController   knows the external pushes in advance and moves the masses as well as
//                      the same actuator limits allow: the physical limit of these actuators.
//
// The oracle's method. With the trunk locked, each axis is decoupled: the sensor force along
// axis a is F_a = m_a xdd_a - P_a(t) (plus the constant weight on Y), where P_a is the push
// on C1 and x_a the mass's position. For every push (with a lead before it and a recovery
// after it) and each axis, the oracle solves
//   minimise  sum_k (m a_k - P_k)^2 h
//   subject to |x_k| <= stroke, |v_k| <= max_speed, |m a_k (+ m g on Y)| <= max_force,
//              x and v back to 0 at the end,
// a convex quadratic programme in the piecewise-constant accelerations a_k (10 ms pieces),
// solved by ADMM (at most 4000 iterations; the constraint violation left is reported per plan,
// measured at up to 3e-4 in m, m/s or N on the paper-like schedule). It then follows the plan
// through the same position loop as every controller: target = x + v_plan / gain.
// Work in progress: the solver's convergence to optimality is not yet demonstrated, so the
// oracle is a strong reference, not yet a proven bound.
#pragma once

#include <array>
#include <vector>

#include "plant/plant.h"
#include "plant/pushes.h"
#include "plant/torso_config.h"

namespace robian {

struct NeutralController {
  Command command(const Measurement&) const { return Command{}; }
};

class OracleController {
 public:
  // Plans every push of the schedule (live pushes are not known in advance and are ignored).
  OracleController(const TorsoConfig& torso, const std::vector<Push>& pushes);

  // The command for the step that starts at measurement m (uses m.time and m.encoder).
  Command command(const Measurement& m) const;

  struct Plan {  // one axis over one episode
    double start_s = 0.0;
    double h = 0.01;
    std::vector<double> x, v;  // at the piece boundaries: size pieces + 1
    double primal_residual = 0.0;
  };
  const std::array<std::vector<Plan>, 3>& plans() const { return plans_; }

 private:
  TorsoConfig torso_;
  std::array<std::vector<Plan>, 3> plans_;  // per axis, sorted by start
};

}  // namespace robian
