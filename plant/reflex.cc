#include "plant/reflex.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <utility>

#include "engine/format.h"
#include "plant/dense_qp.h"

namespace robian {
namespace {

constexpr double kFeasibility = 1e-9;  // allowed excess over a limit, as a fraction of it
constexpr double kGap = 1e-6;          // relative duality gap at which the filter is optimal
constexpr int kMaxRounds = 80;

// The rows of the programme: at every physics step n, the position, the velocity, the motor
// force and the torque-speed curve (|F/F_max + v/v_max| <= 1 when accelerating: with
// |F| <= F_max and |v| <= v_max these four pairs are the DC motor's hexagon of reachable
// (F, v), convex); at every period k, the target.
enum RowKind { kPosition, kVelocity, kForce, kCurve, kTarget, kKinds };

struct AxisProblem {
  int steps = 0, per = 10, taps = 0;  // T physics steps, N per period, L taps
  double h = 0.001;
  std::vector<double> push;  // P_n
  std::vector<double> d;     // d_k, the estimate the filter sees (minus the mean push)
  // The loop's response to u = d (q = e_0) at the start of each step: m a, x, v.
  std::vector<double> f0, x0, v0;
  double stroke = 0, speed = 0, force = 0, carried = 0, fraction = 1;

  int rows_of(RowKind kind) const { return kind == kTarget ? steps / per : steps; }
  // Row (kind, i) as coefficients over the taps, scaled so that its bounds are fractions.
  template <typename Row>
  void row(RowKind kind, int i, Row&& a) const {
    for (int j = 0; j < taps; ++j) {
      if (kind == kTarget) {
        a[j] = i - j >= 0 ? d[i - j] / stroke : 0.0;
        continue;
      }
      const int n = i - j * per;
      if (n < 0) {
        a[j] = 0.0;
        continue;
      }
      switch (kind) {
        case kPosition:
          a[j] = x0[n] / stroke;
          break;
        case kVelocity:
          a[j] = v0[n] / speed;
          break;
        case kForce:
          a[j] = f0[n] / force;
          break;
        default:
          a[j] = f0[n] / force + v0[n] / speed;
          break;
      }
    }
  }
  std::pair<double, double> bounds(RowKind kind) const {
    const double offset = kind == kForce || kind == kCurve ? carried / force : 0.0;
    return {-fraction - offset, fraction - offset};
  }
  // Every row's value for the filter q, by running the linear loop on u = q * d.
  std::array<std::vector<double>, kKinds> values(const Eigen::VectorXd& q, const TorsoConfig& torso,
                                                 int axis) const {
    std::array<std::vector<double>, kKinds> out;
    for (auto& v : out) v.resize(steps);
    out[kTarget].resize(steps / per);
    LinearAxisLoop loop(torso, axis);
    for (int k = 0; k < steps / per; ++k) {
      double u = 0.0;
      for (int j = 0; j < taps && j <= k; ++j) u += q[j] * d[k - j];
      out[kTarget][k] = u / stroke;
      for (int s = 0; s < per; ++s) {
        const int n = k * per + s;
        const double x = loop.position(), v = loop.velocity(), f = loop.step(u);
        out[kPosition][n] = x / stroke;
        out[kVelocity][n] = v / speed;
        out[kForce][n] = f / force;
        out[kCurve][n] = f / force + v / speed;
      }
    }
    return out;
  }
};

// The cost J(q) = h sum_n (f_n(q) - P_n)^2 with f_n(q) = sum_j q_j f0_{n - jN}, as
// 1/2 q'Hq + c'q + r. H's entries depend on the lag between taps only up to the end of the
// schedule, so each lag is one pass over the response.
void cost_terms(const AxisProblem& p, DenseQp& qp) {
  const int L = p.taps, T = p.steps, N = p.per;
  qp.H.setZero(L, L);
  qp.c.setZero(L);
  for (int lag = 0; lag < L; ++lag) {
    // H_{i, i+lag} = 2h sum_{n < T - (i+lag)N} f0_n f0_{n + lag N}: a running sum read at the
    // ends T - jN, from the largest j down.
    double sum = 0.0;
    int n = 0;
    for (int j = L - 1; j >= lag; --j) {
      const int end = std::max(0, T - j * N);
      for (; n < end; ++n) sum += p.f0[n] * (n + lag * N < T ? p.f0[n + lag * N] : 0.0);
      qp.H(j - lag, j) = qp.H(j, j - lag) = 2.0 * p.h * sum;
    }
  }
  for (int j = 0; j < L; ++j) {
    double sum = 0.0;
    for (int n = 0; n + j * N < T; ++n) sum += p.push[n + j * N] * p.f0[n];
    qp.c[j] = -2.0 * p.h * sum;
  }
  double energy = 0.0;
  for (double v : p.push) energy += v * v;
  qp.r = p.h * energy;
}

ReflexCertificate design_axis(const TorsoConfig& torso, int axis, const std::vector<Push>& pushes,
                              double length_s, const ReflexOptions& o, int per,
                              std::vector<double>& taps_out) {
  AxisProblem p;
  p.per = per;
  p.h = torso.step_s;
  p.steps = static_cast<int>(std::lround(length_s / torso.step_s)) / per * per;
  p.taps = std::max(1, static_cast<int>(std::lround(o.memory_s / o.period_s)));
  const ActuatorConfig& act = torso.actuator[axis];
  p.stroke = act.stroke_m, p.speed = act.max_speed_mps, p.force = act.max_force_N;
  p.carried = axis == 1 ? torso.mass[axis] * torso.gravity : 0.0;
  p.fraction = o.limit_fraction;

  // The pushes as the plant applies them, at the start of each physics step.
  p.push.assign(p.steps, 0.0);
  for (const Push& push : pushes) {
    if (static_cast<int>(push.axis) != axis) continue;
    const int first = std::max(0, static_cast<int>(std::floor(push.start_s / p.h)) - 1);
    const int last = std::min(p.steps - 1, static_cast<int>(std::ceil(push.end_s() / p.h)) + 1);
    for (int n = first; n <= last; ++n) p.push[n] += push.force_at(n * p.h);
  }
  const int periods = p.steps / per;
  p.d.assign(periods, 0.0);
  for (int k = 1; k < periods; ++k) {
    double sum = 0.0;
    for (int s = 0; s < per; ++s) sum += p.push[(k - 1) * per + s];
    p.d[k] = -sum / per;
  }
  p.f0.resize(p.steps), p.x0.resize(p.steps), p.v0.resize(p.steps);
  {
    LinearAxisLoop loop(torso, axis);
    for (int n = 0; n < p.steps; ++n) {
      p.x0[n] = loop.position(), p.v0[n] = loop.velocity();
      p.f0[n] = loop.step(p.d[n / per]);
    }
  }

  ReflexCertificate cert;
  DenseQp qp;
  cost_terms(p, qp);
  cert.none_cost = qp.r;
  taps_out.assign(p.taps, 0.0);
  if (qp.r == 0.0) {  // no push on this axis: nothing to do, and holding is optimal
    cert.status = "no pushes";
    return cert;
  }
  qp.A.resize(0, p.taps);
  qp.lo.resize(0);
  qp.hi.resize(0);
  Eigen::VectorXd q = qp.unconstrained(), y = Eigen::VectorXd::Zero(0);
  std::set<std::pair<int, int>> held;
  for (cert.rounds = 1; cert.rounds <= kMaxRounds; ++cert.rounds) {
    // The rows the filter exceeds: in each run of consecutive exceeded steps, the worst.
    const auto values = p.values(q, torso, axis);
    std::vector<std::pair<int, int>> added;
    double worst = 0.0;
    for (int kind = 0; kind < kKinds; ++kind) {
      const auto [lo, hi] = p.bounds(static_cast<RowKind>(kind));
      const auto& v = values[kind];
      int best = -1;
      double best_excess = 0.0;
      for (std::size_t i = 0; i <= v.size(); ++i) {
        const double excess = i < v.size() ? std::max(v[i] - hi, lo - v[i]) : 0.0;
        if (excess > kFeasibility) {
          if (excess > best_excess) best_excess = excess, best = static_cast<int>(i);
          continue;
        }
        if (best >= 0 && held.insert({kind, best}).second) added.push_back({kind, best});
        worst = std::max(worst, best_excess);
        best = -1, best_excess = 0.0;
      }
    }
    cert.primal_residual = worst;
    if (added.empty()) break;
    const int old_rows = static_cast<int>(qp.A.rows()), rows = old_rows + static_cast<int>(added.size());
    qp.A.conservativeResize(rows, p.taps);
    qp.lo.conservativeResize(rows);
    qp.hi.conservativeResize(rows);
    for (int r = old_rows; r < rows; ++r) {
      const auto [kind, i] = added[r - old_rows];
      p.row(static_cast<RowKind>(kind), i, qp.A.row(r));
      std::tie(qp.lo[r], qp.hi[r]) = p.bounds(static_cast<RowKind>(kind));
    }
    const DenseQpSolution s = solve_dense_qp(qp, q);
    cert.iterations += s.iterations;
    cert.status = s.status;
    if (s.q.size() != p.taps || !s.q.allFinite()) break;
    q = s.q;
    y = s.y;
  }
  cert.rows = static_cast<int>(qp.A.rows());
  cert.cost = qp.cost(q);
  cert.lower_bound =
      y.size() == qp.A.rows() ? qp.dual_bound(y) : qp.dual_bound(Eigen::VectorXd::Zero(qp.A.rows()));
  for (int j = 0; j < p.taps; ++j) taps_out[j] = q[j];
  return cert;
}

}  // namespace

void ReflexOptions::validate() const {
  if (!(std::isfinite(period_s) && period_s > 0))
    throw std::invalid_argument(cat("reflex period_s = ", period_s, ": must be > 0"));
  if (!(std::isfinite(memory_s) && memory_s >= period_s && memory_s <= 10.0))
    throw std::invalid_argument(cat("reflex.memory_s = ", memory_s, ": must lie in [", period_s, ", 10] s"));
  if (!(limit_fraction > 0 && limit_fraction <= 1))
    throw std::invalid_argument(cat("reflex.limit_fraction = ", limit_fraction, ": must lie in ]0, 1]"));
}

bool ReflexCertificate::certified() const {
  return primal_residual <= kFeasibility && cost - lower_bound <= kGap * std::max(cost, 1e-12);
}

bool ReflexDesign::certified() const {
  return std::all_of(certificate.begin(), certificate.end(), [](const auto& c) { return c.certified(); });
}

ReflexDesign design_reflex(const TorsoConfig& torso, const std::vector<Push>& pushes, double length_s,
                           const ReflexOptions& options) {
  torso.validate();
  options.validate();
  const double ratio = options.period_s / torso.step_s;
  if (std::abs(ratio - std::round(ratio)) > 1e-9 * ratio || ratio < 1 - 1e-9)
    throw std::invalid_argument(cat("reflex period ", options.period_s,
                                    " s: not a whole number of physics steps (", torso.step_s, " s)"));
  if (!(std::isfinite(length_s) && length_s >= options.period_s))
    throw std::invalid_argument(cat("reflex design length ", length_s, " s: must be at least one period"));
  ReflexDesign design;
  design.options = options;
  design.steps_per_period = static_cast<int>(std::lround(ratio));
  for (int axis = 0; axis < 3; ++axis)
    design.certificate[axis] =
        design_axis(torso, axis, pushes, length_s, options, design.steps_per_period, design.taps[axis]);
  return design;
}

ReflexController::ReflexController(const TorsoConfig& torso, const ReflexDesign& design)
    : axes_{Axis{LinearAxisLoop(torso, 0), {}, {}}, Axis{LinearAxisLoop(torso, 1), {}, {}},
            Axis{LinearAxisLoop(torso, 2), {}, {}}},
      weight_N_(torso.total_mass() * torso.gravity),
      steps_(design.steps_per_period) {
  for (int a = 0; a < 3; ++a) {
    axes_[a].taps = design.taps[a];
    if (axes_[a].taps.empty()) axes_[a].taps.assign(1, 0.0);
    axes_[a].d.assign(axes_[a].taps.size(), 0.0);
    axes_[a].stroke = torso.actuator[a].stroke_m;
  }
  reset();
}

void ReflexController::reset() {
  for (Axis& ax : axes_) {
    ax.model.reset();
    std::fill(ax.d.begin(), ax.d.end(), 0.0);
    ax.sum_force = ax.sum_model = ax.target = 0.0;
    ax.count = ax.count_model = 0;
  }
  calls_ = period_index_ = 0;
}

Command ReflexController::command(const Measurement& m) {
  const bool tick = calls_ % static_cast<std::uint64_t>(steps_) == 0;
  Command c;
  for (int a = 0; a < 3; ++a) {
    Axis& ax = axes_[a];
    ax.sum_force += m.wrench.force[a] - (a == 1 ? weight_N_ : 0.0);
    ++ax.count;
    if (tick) {
      // The period's estimate of minus the push: the mean force less the model's share of it.
      const double model = ax.count_model > 0 ? ax.sum_model / ax.count_model : 0.0;
      const std::size_t L = ax.d.size();
      ax.d[period_index_ % L] = ax.sum_force / ax.count - model;
      double u = 0.0;
      for (std::size_t j = 0; j < L && j <= period_index_; ++j)
        u += ax.taps[j] * ax.d[(period_index_ - j) % L];
      ax.target = std::isfinite(u) ? std::clamp(u, -ax.stroke, ax.stroke) : ax.target;
      ax.sum_force = ax.sum_model = 0.0;
      ax.count = ax.count_model = 0;
    }
    // The model steps with the target the plant is about to get, as the board will.
    ax.sum_model += ax.model.step(ax.target);
    ++ax.count_model;
    c.target[a] = ax.target;
  }
  if (tick) ++period_index_;
  ++calls_;
  return c;
}

}  // namespace robian
