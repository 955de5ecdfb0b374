// Two of the three references every learned controller is measured against (the third, the
// reflex, is reference/reflex.h):
//
//   NeutralController  "none": the masses held at neutral.
//   OracleController   knows the external pushes in advance and moves the masses as well as
//                      the same actuator limits allow: the physical limit of these actuators.
//
// The oracle's method. With the trunk locked, each axis is decoupled: the sensor force along
// axis a is F_a = m_a xdd_a - P_a(t) (plus the constant weight on Y), where P_a is the push
// on C1 and x_a the mass's position. Whatever the masses do, the impulse of a push goes
// through the sensor (the masses start and end at rest); all a controller can do is spread
// it over time, within the strokes. For every push (with a lead before it and a recovery
// after it, merged where they overlap) and each axis, the oracle solves
//   minimise  J = sum_k (m a_k - P_k)^2 h
//   subject to |x_k| <= stroke, |v_k| <= max_speed, |m a_k (+ m g on Y)| <= max_force,
//              x and v back to 0 at the end,
// a convex quadratic programme in the piecewise-constant accelerations a_k (10 ms pieces).
// It is solved by ADMM with an adaptive step, then polished by an exact solve on the active
// constraints, and certified: each plan carries a lower bound on J from weak duality, and is
// accepted when it is within the limits (1e-9) and its cost is within 1e-6 (relative) of
// that bound. Within this discretisation and the episodes' rest-at-neutral boundaries, no
// plan can do better. The oracle follows its plan through the boards' PD position loop, which
// asks for F = m (w^2 (T - x) - 2 zeta w v): it streams, at the sensor rate and past the
// boards' command path, the target T = x_plan + (a_plan + 2 zeta w v_plan) / w^2 that asks for
// the plan's acceleration, with feedback on any drift from it.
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

struct OraclePlan {  // one axis over one episode
  double start_s = 0.0;
  double h = 0.01;
  std::vector<double> x, v;  // at the piece boundaries: size pieces + 1
  // The certificate: the plan's cost J (N^2 s), a proven lower bound on the J of any plan
  // within the limits, and how far the plan exceeds the limits (m, m/s or N).
  double cost = 0.0;
  double lower_bound = 0.0;
  double primal_residual = 0.0;
  int iterations = 0;
  bool polished = false;  // finished by an exact solve on the active constraints
  bool certified() const;
};

// The programme above for one axis: the mass, the constant force its motor also carries
// (the weight on Y), its limits, and the mean push over each 10 ms piece.
OraclePlan plan_episode(double mass, double carried_force_N, const ActuatorConfig& actuator, double start_s,
                        const std::vector<double>& push_per_piece);

class OracleController {
 public:
  // Plans every push of the schedule (live pushes are not known in advance and are ignored),
  // each from lead_s before it starts. With lead_s = 0 it is the *onset* oracle: it knows a
  // push's whole course from its first instant, not before: a ceiling for causal controllers
  // that includes their knowing the future of a push once it has begun.
  static constexpr double kDefaultLead = 0.3;
  OracleController(const TorsoConfig& torso, const std::vector<Push>& pushes, double lead_s = kDefaultLead);

  // The command for the step that starts at measurement m (uses m.time and m.encoder).
  Command command(const Measurement& m) const;

  using Plan = OraclePlan;
  const std::array<std::vector<Plan>, 3>& plans() const { return plans_; }

 private:
  TorsoConfig torso_;
  std::array<std::vector<Plan>, 3> plans_;  // per axis, sorted by start
};

}  // namespace robian
