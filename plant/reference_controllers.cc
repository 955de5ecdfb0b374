#include "plant/reference_controllers.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace robian {
namespace {

constexpr double kPiece = 0.01;      // plan resolution (s)
constexpr double kLead = 0.3;        // the oracle may start moving this long before a push
constexpr double kRecovery = 1.0;    // ... and has this long after it to return to neutral
constexpr int kIterations = 4000;    // ADMM iterations, at most
constexpr double kTolerance = 1e-6;  // stop once the constraint violation is below this

struct Episode {
  double start, end;
  std::vector<const Push*> pushes;
};

// Minimises sum (m a_k - p_k)^2 subject to box constraints on the force, velocity and
// position sequences that the accelerations a produce from rest at neutral.
OracleController::Plan solve(double mass, double weight_force, const ActuatorConfig& act, double start,
                             const Eigen::VectorXd& p) {
  const int n = static_cast<int>(p.size());
  const double h = kPiece;
  // Rows: forces m a (n), velocities v_1..v_n (n), positions x_1..x_n (n); v_k = h sum a_j,
  // x_k = h sum v_j (semi-implicit Euler, as the simulation integrates).
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3 * n, n);
  for (int k = 0; k < n; ++k) {
    A(k, k) = mass;
    for (int j = 0; j <= k; ++j) {
      A(n + k, j) = h;
      A(2 * n + k, j) = h * h * (k - j + 1);
    }
  }
  Eigen::VectorXd lo(3 * n), hi(3 * n);
  for (int k = 0; k < n; ++k) {
    lo[k] = -act.max_force_N - weight_force;  // the motor also carries the weight on Y
    hi[k] = act.max_force_N - weight_force;
    lo[n + k] = -act.max_speed_mps;
    hi[n + k] = act.max_speed_mps;
    lo[2 * n + k] = -act.stroke_m;
    hi[2 * n + k] = act.stroke_m;
  }
  lo[2 * n - 1] = hi[2 * n - 1] = 0.0;  // at rest at the end...
  lo[3 * n - 1] = hi[3 * n - 1] = 0.0;  // ...and at neutral

  // ADMM on  min 1/2 a' Q a + q' a  s.t.  z = A a in [lo, hi], with rows scaled to unit norm.
  Eigen::VectorXd scale = A.rowwise().norm().cwiseInverse();
  const Eigen::MatrixXd As = scale.asDiagonal() * A;
  const Eigen::VectorXd los = scale.cwiseProduct(lo), his = scale.cwiseProduct(hi);
  const double rho = 10.0 * mass * mass, sigma = 1e-9;
  const Eigen::MatrixXd K = 2.0 * mass * mass * Eigen::MatrixXd::Identity(n, n) +
                            sigma * Eigen::MatrixXd::Identity(n, n) + rho * As.transpose() * As;
  const Eigen::LLT<Eigen::MatrixXd> llt(K);
  const Eigen::VectorXd q = -2.0 * mass * p;
  Eigen::VectorXd a = (p / mass), z = (As * a).cwiseMax(los).cwiseMin(his), y = Eigen::VectorXd::Zero(3 * n);
  for (int it = 0; it < kIterations; ++it) {
    a = llt.solve(sigma * a - q + As.transpose() * (rho * z - y));
    const Eigen::VectorXd Aa = As * a;
    z = (Aa + y / rho).cwiseMax(los).cwiseMin(his);
    y += rho * (Aa - z);
    if (it % 50 == 49) {
      const Eigen::VectorXd raw = A * a;
      const double violation = (raw - raw.cwiseMax(lo).cwiseMin(hi)).lpNorm<Eigen::Infinity>();
      if (violation < kTolerance) break;
    }
  }
  // The plan integrates the accelerations as found; what violation is left is reported.
  OracleController::Plan plan;
  plan.start_s = start;
  plan.h = h;
  plan.x.assign(n + 1, 0.0);
  plan.v.assign(n + 1, 0.0);
  for (int k = 0; k < n; ++k) {
    plan.v[k + 1] = plan.v[k] + h * a[k];
    plan.x[k + 1] = plan.x[k] + h * plan.v[k + 1];
  }
  const Eigen::VectorXd raw = A * a;
  plan.primal_residual = (raw - raw.cwiseMax(lo).cwiseMin(hi)).lpNorm<Eigen::Infinity>();
  return plan;
}

}  // namespace

OracleController::OracleController(const TorsoConfig& torso, const std::vector<Push>& pushes)
    : torso_(torso) {
  torso_.validate();
  for (int axis = 0; axis < 3; ++axis) {
    // Episodes: pushes on this axis, widened by lead and recovery, merged where they overlap.
    std::vector<Episode> episodes;
    for (const Push& p : pushes) {
      if (static_cast<int>(p.axis) != axis) continue;
      const double start = std::max(0.0, p.start_s - kLead), end = p.end_s() + kRecovery;
      if (!episodes.empty() && start <= episodes.back().end) {
        episodes.back().end = std::max(episodes.back().end, end);
        episodes.back().pushes.push_back(&p);
      } else {
        episodes.push_back({start, end, {&p}});
      }
    }
    for (const Episode& e : episodes) {
      const int n = static_cast<int>(std::ceil((e.end - e.start) / kPiece));
      Eigen::VectorXd force = Eigen::VectorXd::Zero(n);  // mean push over each piece
      for (const Push* p : e.pushes)
        for (int k = 0; k < n; ++k) {
          const double t0 = e.start + k * kPiece, t1 = t0 + kPiece;
          const double overlap = std::max(0.0, std::min(t1, p->end_s()) - std::max(t0, p->start_s));
          force[k] += p->force_N * overlap / kPiece;
        }
      const double weight = axis == 1 ? torso_.mass[axis] * torso_.gravity : 0.0;  // the Y motor holds it
      plans_[axis].push_back(solve(torso_.mass[axis], weight, torso_.actuator[axis], e.start, force));
    }
  }
}

Command OracleController::command(const Measurement& m) const {
  Command c;
  for (int axis = 0; axis < 3; ++axis) {
    const auto& plans = plans_[axis];
    // The plan covering the step [t, t + step): its velocity at the step's end.
    const double t = m.time + torso_.step_s;
    auto it = std::upper_bound(plans.begin(), plans.end(), t,
                               [](double time, const Plan& p) { return time < p.start_s; });
    if (it == plans.begin()) continue;
    const Plan& plan = *std::prev(it);
    const double u = (t - plan.start_s) / plan.h;
    const int k = static_cast<int>(u);
    if (k >= static_cast<int>(plan.v.size()) - 1) continue;  // past the episode: neutral
    const double frac = u - k;
    const double v = plan.v[k] + frac * (plan.v[k + 1] - plan.v[k]);
    const double x = plan.x[k] + frac * (plan.x[k + 1] - plan.x[k]);
    // Through the same position loop as any controller: it will move at v, correcting drift.
    c.target[axis] = x + v / torso_.actuator[axis].position_gain_per_s;
  }
  return c;
}

}  // namespace robian
