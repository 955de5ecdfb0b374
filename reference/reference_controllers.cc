#include "reference/reference_controllers.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace robian {
namespace {

constexpr double kPiece = 0.01;    // plan resolution (s)
constexpr double kRecovery = 1.0;  // ... and has this long after it to return to neutral
constexpr int kMaxIterations = 20000;
constexpr int kCheckEvery = 25;        // residuals, certificate and step size are revisited this often
constexpr double kFeasibility = 1e-9;  // constraint violation allowed, in m, m/s or N
constexpr double kGap = 1e-6;          // relative duality gap at which the plan is optimal
constexpr double kPolishFrom = 1e-2;   // ADMM hands over to polishing at this accuracy

struct Episode {
  double start, end;
  std::vector<const Push*> pushes;
};

// The quadratic programme of one axis over one episode, in the accelerations a_k:
//   J(a) = sum_k (m a_k - p_k)^2   subject to   lo <= C a <= hi,
// where C stacks the motor forces m a_k, the velocities v_{k+1} = v_k + h a_k and the
// positions x_{k+1} = x_k + h v_k + h^2 a_k / 2 (exact for piecewise-constant accelerations,
// which the oracle then follows at the sensor rate).
// Each row of C is scaled to unit norm, which conditions ADMM; the scaled rows are applied
// with running sums, in O(n).
struct AxisProgramme {
  int n;
  double mass, h;
  Eigen::VectorXd p, lo, hi, row_scale;  // bounds already scaled

  Eigen::VectorXd apply(const Eigen::VectorXd& a) const {  // C a, scaled
    Eigen::VectorXd out(3 * n);
    double v = 0.0, x = 0.0;
    for (int k = 0; k < n; ++k) {
      x += h * v + 0.5 * h * h * a[k];
      v += h * a[k];
      out[k] = mass * a[k];
      out[n + k] = v;
      out[2 * n + k] = x;
    }
    return out.cwiseProduct(row_scale);
  }
  Eigen::VectorXd apply_transpose(const Eigen::VectorXd& y_in) const {  // C' y, scaled
    const Eigen::VectorXd y = y_in.cwiseProduct(row_scale);
    Eigen::VectorXd out(n);
    // out_j = m y_f,j + h sum_{k>=j} y_v,k + h^2 sum_{k>=j} (k - j + 1/2) y_x,k, by running sums.
    double sum_x = 0.0, sum_kx = 0.0, sum_v = 0.0;
    for (int j = n - 1; j >= 0; --j) {
      sum_kx += sum_x;  // sum_{k>j} (k - j) y_x,k
      sum_x += y[2 * n + j];
      sum_v += y[n + j];
      out[j] = mass * y[j] + h * sum_v + h * h * (sum_kx + 0.5 * sum_x);
    }
    return out;
  }
  // Row i of C, unscaled: force rows m e_k; velocity rows h on j <= k; position rows
  // h^2 (k - j + 1/2) on j <= k.
  Eigen::RowVectorXd unscaled_row(int i) const {
    Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(n);
    const int k = i % n;
    if (i < n)
      r[k] = mass;
    else if (i < 2 * n)
      r.head(k + 1).setConstant(h);
    else
      for (int j = 0; j <= k; ++j) r[j] = h * h * (k - j + 0.5);
    return r;
  }
  Eigen::RowVectorXd row(int i) const { return row_scale[i] * unscaled_row(i); }
  // C' C of the scaled rows, a column at a time through the O(n) products.
  Eigen::MatrixXd gram() const {
    Eigen::MatrixXd g(n, n);
    Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
    for (int j = 0; j < n; ++j) {
      e[j] = 1.0;
      g.col(j) = apply_transpose(apply(e));
      e[j] = 0.0;
    }
    return g;
  }
  // J and the largest constraint violation, unscaled.
  double cost(const Eigen::VectorXd& a) const { return (mass * a - p).squaredNorm(); }
  double violation(const Eigen::VectorXd& a) const {
    const Eigen::VectorXd c = apply(a);
    return ((c - c.cwiseMax(lo).cwiseMin(hi)).cwiseQuotient(row_scale)).lpNorm<Eigen::Infinity>();
  }
  // Weak duality: for any multipliers y, J* >= min_a [J(a) + y'C a] - max_{lo<=z<=hi} y'z.
  // With J's Hessian 2 m^2 I the inner minimum is closed-form, so this is a certified lower
  // bound on the best any plan can do.
  double dual_bound(const Eigen::VectorXd& y) const {
    const Eigen::VectorXd g = -2.0 * mass * p + apply_transpose(y);  // q + C'y
    double support = 0.0;
    for (int i = 0; i < 3 * n; ++i) support += y[i] > 0 ? y[i] * hi[i] : y[i] * lo[i];
    return -g.squaredNorm() / (4.0 * mass * mass) - support + p.squaredNorm();
  }
};

// Polishing: guess the active constraints from ADMM's iterates (OSQP's rule: a row is held at
// its upper bound if hi - z < y, at its lower bound if z - lo < -y), solve the programme with
// those rows as equalities exactly, then refine the guess as an active-set method does: add
// the rows the solution violates, drop those whose multiplier has the wrong sign. Returns
// false if no guess within a few rounds gives a plan within the limits; the caller checks
// optimality through the duality gap either way.
// `last_guess` skips a guess already tried.
bool polish(const AxisProgramme& qp, const Eigen::VectorXd& z, const Eigen::VectorXd& y,
            std::vector<int>& last_guess, Eigen::VectorXd& a_out, Eigen::VectorXd& y_out) {
  const int rows_total = 3 * qp.n;
  std::vector<int> held(rows_total, 0);  // +1 upper, -1 lower, 0 free
  for (int i = 0; i < rows_total; ++i) {
    if (qp.lo[i] == qp.hi[i] || qp.hi[i] - z[i] < y[i])
      held[i] = +1;
    else if (z[i] - qp.lo[i] < -y[i])
      held[i] = -1;
  }
  if (held == last_guess) return false;
  last_guess = held;
  const double q_diag = 2.0 * qp.mass * qp.mass;
  const Eigen::VectorXd free = qp.p / qp.mass;
  for (int round = 0; round < 10; ++round) {
    std::vector<int> rows;
    for (int i = 0; i < rows_total; ++i)
      if (held[i] != 0) rows.push_back(i);
    const int m = static_cast<int>(rows.size());
    Eigen::MatrixXd ca(m, qp.n);
    Eigen::VectorXd b(m);
    for (int r = 0; r < m; ++r) {
      ca.row(r) = qp.row(rows[r]);
      b[r] = held[rows[r]] > 0 ? qp.hi[rows[r]] : qp.lo[rows[r]];
    }
    // J = m^2 |a - p/m|^2 is isotropic about the free optimum, so the equality-constrained
    // optimum is that point plus the least-norm step onto the held rows, step = C_A' w with
    // (C_A C_A') w = b - C_A p/m, and stationarity (2 m^2 step + C_A' nu = 0) gives
    // nu = -2 m^2 w. The held rows can be dependent (the end's rows with their neighbours),
    // so the system is regularised and refined (iterated Tikhonov), which converges for the
    // consistent right-hand sides that arise here.
    const Eigen::MatrixXd gram = ca * ca.transpose();
    Eigen::MatrixXd regularised = gram;
    const double delta = 1e-9 * std::max(1.0, gram.diagonal().maxCoeff());
    regularised.diagonal().array() += delta;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(regularised);
    const Eigen::VectorXd rhs = b - ca * free;
    Eigen::VectorXd w = ldlt.solve(rhs);
    for (int refine = 0; refine < 4; ++refine) w += ldlt.solve(rhs - gram * w);
    const Eigen::VectorXd a = free + ca.transpose() * w;
    const Eigen::VectorXd nu = -q_diag * w;
    const Eigen::VectorXd ca_all = qp.apply(a);
    bool changed = false;
    for (int i = 0; i < rows_total; ++i) {
      const double slack = 1e-12 * std::max(1.0, std::abs(qp.hi[i]));
      if (held[i] == 0 && ca_all[i] > qp.hi[i] + slack) held[i] = +1, changed = true;
      if (held[i] == 0 && ca_all[i] < qp.lo[i] - slack) held[i] = -1, changed = true;
    }
    for (int r = 0; r < m; ++r) {
      const int i = rows[r];
      if (qp.lo[i] == qp.hi[i]) continue;
      if (nu[r] * held[i] < 0) held[i] = 0, changed = true;
    }
    if (!changed || round == 9) {
      if (qp.violation(a) > kFeasibility) return false;
      a_out = a;
      y_out.setZero(rows_total);
      for (int r = 0; r < m; ++r) y_out[rows[r]] = nu[r];
      return true;
    }
  }
  return false;
}

// ADMM (the splitting z = C a, z in the box) with the step size rho adapted to balance the
// primal and dual residuals, as OSQP does. Stops when the plan is feasible to kFeasibility and
// its cost is within kGap of the dual bound.
}  // namespace

bool OraclePlan::certified() const {
  return primal_residual <= kFeasibility && cost - lower_bound <= kGap * std::max(cost, 1e-12);
}

OraclePlan plan_episode(double mass, double weight_force, const ActuatorConfig& act, double start,
                        const std::vector<double>& push_per_piece) {
  const Eigen::VectorXd p = Eigen::Map<const Eigen::VectorXd>(push_per_piece.data(), push_per_piece.size());
  const int n = static_cast<int>(p.size());
  AxisProgramme qp{
      n, mass, kPiece, p, Eigen::VectorXd(3 * n), Eigen::VectorXd(3 * n), Eigen::VectorXd(3 * n)};
  for (int k = 0; k < n; ++k) {
    qp.lo[k] = -act.max_force_N - weight_force;  // the motor also carries the weight on Y
    qp.hi[k] = act.max_force_N - weight_force;
    qp.lo[n + k] = -act.max_speed_mps;
    qp.hi[n + k] = act.max_speed_mps;
    qp.lo[2 * n + k] = -act.stroke_m;
    qp.hi[2 * n + k] = act.stroke_m;
  }
  qp.lo[2 * n - 1] = qp.hi[2 * n - 1] = 0.0;  // at rest at the end...
  qp.lo[3 * n - 1] = qp.hi[3 * n - 1] = 0.0;  // ...and at neutral
  for (int i = 0; i < 3 * n; ++i) qp.row_scale[i] = 1.0 / qp.unscaled_row(i).norm();
  qp.lo = qp.lo.cwiseProduct(qp.row_scale);
  qp.hi = qp.hi.cwiseProduct(qp.row_scale);
  const Eigen::MatrixXd gram = qp.gram();

  const double q_diag = 2.0 * mass * mass, sigma = 1e-9;
  double rho = q_diag;
  Eigen::LLT<Eigen::MatrixXd> llt;
  auto factor = [&] {
    Eigen::MatrixXd k = rho * gram;
    k.diagonal().array() += q_diag + sigma;
    llt.compute(k);
  };
  factor();
  const Eigen::VectorXd q = -2.0 * mass * p;
  Eigen::VectorXd a = p / mass;
  Eigen::VectorXd z = qp.apply(a).cwiseMax(qp.lo).cwiseMin(qp.hi);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(3 * n);
  OraclePlan plan;
  std::vector<int> last_guess;
  for (int it = 1; it <= kMaxIterations; ++it) {
    a = llt.solve(sigma * a - q + qp.apply_transpose(rho * z - y));
    const Eigen::VectorXd ca = qp.apply(a);
    z = (ca + y / rho).cwiseMax(qp.lo).cwiseMin(qp.hi);
    y += rho * (ca - z);
    if (it % kCheckEvery != 0) continue;
    plan.iterations = it;
    const double cost = qp.cost(a), bound = qp.dual_bound(y);
    plan.cost = cost;
    plan.lower_bound = bound;
    plan.primal_residual = qp.violation(a);
    if (plan.primal_residual < kFeasibility && cost - bound <= kGap * std::max(cost, 1e-12)) break;
    if (plan.primal_residual < kPolishFrom && cost - bound <= kPolishFrom * std::max(cost, 1e-12)) {
      Eigen::VectorXd a_polished, y_polished;
      if (polish(qp, z, y, last_guess, a_polished, y_polished)) {
        const double polished_cost = qp.cost(a_polished);
        // Both multiplier sets give valid bounds; keep the better one.
        const double polished_bound = std::max(bound, qp.dual_bound(y_polished));
        if (polished_cost - polished_bound <= kGap * std::max(polished_cost, 1e-12)) {
          a = a_polished;
          plan.cost = polished_cost;
          plan.lower_bound = polished_bound;
          plan.primal_residual = qp.violation(a);
          plan.polished = true;
          break;
        }
      }
    }
    // Step-size adaptation from the scaled residuals.
    const double primal =
        (ca - z).lpNorm<Eigen::Infinity>() /
        std::max(1e-12, std::max(ca.lpNorm<Eigen::Infinity>(), z.lpNorm<Eigen::Infinity>()));
    const Eigen::VectorXd cty = qp.apply_transpose(y);
    const double dual =
        (q_diag * a + q + cty).lpNorm<Eigen::Infinity>() /
        std::max(1e-12, std::max({(q_diag * a).lpNorm<Eigen::Infinity>(), cty.lpNorm<Eigen::Infinity>(),
                                  q.lpNorm<Eigen::Infinity>()}));
    const double proposed = rho * std::sqrt(std::max(primal, 1e-15) / std::max(dual, 1e-15));
    if (proposed > 5.0 * rho || proposed < 0.2 * rho) {
      rho = std::clamp(proposed, 1e-6 * q_diag, 1e6 * q_diag);
      factor();
    }
  }
  // The plan integrates the accelerations as found.
  plan.start_s = start;
  plan.h = kPiece;
  plan.x.assign(n + 1, 0.0);
  plan.v.assign(n + 1, 0.0);
  for (int k = 0; k < n; ++k) {
    plan.x[k + 1] = plan.x[k] + kPiece * plan.v[k] + 0.5 * kPiece * kPiece * a[k];
    plan.v[k + 1] = plan.v[k] + kPiece * a[k];
  }
  plan.cost *= kPiece;  // sum (m a - p)^2 h: N^2 s
  plan.lower_bound *= kPiece;
  return plan;
}

OracleController::OracleController(const TorsoConfig& torso, const std::vector<Push>& pushes, double lead_s)
    : torso_(torso) {
  if (!(std::isfinite(lead_s) && lead_s >= 0)) throw std::invalid_argument("oracle lead_s must be >= 0");
  torso_.validate();
  for (int axis = 0; axis < 3; ++axis) {
    // Episodes: pushes on this axis, widened by lead and recovery, merged where they overlap.
    std::vector<Episode> episodes;
    for (const Push& p : pushes) {
      if (static_cast<int>(p.axis) != axis) continue;
      const double start = std::max(0.0, p.start_s - lead_s), end = p.end_s() + kRecovery;
      if (!episodes.empty() && start <= episodes.back().end) {
        episodes.back().end = std::max(episodes.back().end, end);
        episodes.back().pushes.push_back(&p);
      } else {
        episodes.push_back({start, end, {&p}});
      }
    }
    for (const Episode& e : episodes) {
      const int n = static_cast<int>(std::ceil((e.end - e.start) / kPiece));
      std::vector<double> force(n, 0.0);  // mean push over each piece
      for (const Push* p : e.pushes)
        for (int k = 0; k < n; ++k) {
          const double t0 = e.start + k * kPiece;
          force[k] += p->impulse_between(t0, t0 + kPiece) / kPiece;
        }
      const double weight = axis == 1 ? torso_.mass[axis] * torso_.gravity : 0.0;  // the Y motor holds it
      plans_[axis].push_back(plan_episode(torso_.mass[axis], weight, torso_.actuator[axis], e.start, force));
    }
  }
}

Command OracleController::command(const Measurement& m) const {
  Command c;
  for (int axis = 0; axis < 3; ++axis) {
    const auto& plans = plans_[axis];
    // The plan at the step's start, where the board's loop computes its force.
    const double t = m.time;
    auto it = std::upper_bound(plans.begin(), plans.end(), t,
                               [](double time, const Plan& p) { return time < p.start_s; });
    if (it == plans.begin()) continue;
    const Plan& plan = *std::prev(it);
    const double u = (t - plan.start_s) / plan.h;
    const int k = static_cast<int>(u);
    if (k >= static_cast<int>(plan.v.size()) - 1) continue;  // past the episode: neutral
    // The plan within the piece: constant acceleration from the piece's start.
    const double a = (plan.v[k + 1] - plan.v[k]) / plan.h, tau = (u - k) * plan.h;
    const double v = plan.v[k] + a * tau;
    const double x = plan.x[k] + plan.v[k] * tau + 0.5 * a * tau * tau;
    // Through the same position loop as any controller, F = m (w^2 (T - x) - 2 zeta w v): the
    // target that asks for the plan's acceleration, with feedback on any drift from it.
    const ActuatorConfig& act = torso_.actuator[axis];
    const double w = act.omega();
    c.target[axis] = x + (a + 2.0 * act.damping * w * v) / (w * w);
  }
  return c;
}

}  // namespace robian
