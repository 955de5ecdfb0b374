#include "reference/reflex.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <utility>

#include "base/format.h"
#include "reference/dense_qp.h"

namespace robian {
namespace {

constexpr double kFeasibility = 1e-9;  // allowed excess over a limit, as a fraction of it
constexpr double kGap = 1e-3;          // relative duality gap: within 0.1 % of the best filter of the class
constexpr int kMaxRounds = 80;

// The rows of the programme: at every physics step n, the position, the velocity, the motor
// force and the torque-speed curve (|F/F_max + v/v_max| <= 1 when accelerating: with
// |F| <= F_max and |v| <= v_max these four pairs are the DC motor's hexagon of reachable
// (F, v), convex); at every period k, the target.
enum RowKind { kPosition, kVelocity, kForce, kCurve, kTarget, kKinds };

struct AxisProblem {
  int steps = 0, per = 10;  // T physics steps, N per period
  double h = 0.001;
  std::vector<double> push;                  // P_n
  std::vector<std::vector<double>> feature;  // phi_f(k) from d_k = minus the period's mean push
  std::vector<int> taps, offset;             // per feature: its taps, and its first variable
  // The loop's response to u = phi_f at the start of each step: m a, x, v.
  std::vector<std::vector<double>> f0, x0, v0;
  double stroke = 0, speed = 0, force = 0, carried = 0, fraction = 1;

  int features() const { return static_cast<int>(feature.size()); }
  int variables() const { return offset.back() + taps.back(); }
  // Row (kind, i) as coefficients over (feature, tap), scaled so that its bounds are fractions.
  template <typename Row>
  void row(RowKind kind, int i, Row&& a) const {
    for (int f = 0; f < features(); ++f)
      for (int j = 0; j < taps[f]; ++j) {
        double& out = a[offset[f] + j];
        if (kind == kTarget) {
          out = i - j >= 0 ? feature[f][i - j] / stroke : 0.0;
          continue;
        }
        const int n = i - j * per;
        if (n < 0) {
          out = 0.0;
          continue;
        }
        switch (kind) {
          case kPosition:
            out = x0[f][n] / stroke;
            break;
          case kVelocity:
            out = v0[f][n] / speed;
            break;
          case kForce:
            out = f0[f][n] / force;
            break;
          default:
            out = f0[f][n] / force + v0[f][n] / speed;
            break;
        }
      }
  }
  std::pair<double, double> bounds(RowKind kind) const {
    const double offset_force = kind == kForce || kind == kCurve ? carried / force : 0.0;
    return {-fraction - offset_force, fraction - offset_force};
  }
  // Every row's value for the filter q, by running the linear loop on u = sum_f q_f * phi_f.
  std::array<std::vector<double>, kKinds> values(const Eigen::VectorXd& q, const TorsoConfig& torso,
                                                 int axis) const {
    std::array<std::vector<double>, kKinds> out;
    for (auto& v : out) v.resize(steps);
    out[kTarget].resize(steps / per);
    LinearAxisLoop loop(torso, axis);
    for (int k = 0; k < steps / per; ++k) {
      double u = 0.0;
      for (int f = 0; f < features(); ++f)
        for (int j = 0; j < taps[f] && j <= k; ++j) u += q[offset[f] + j] * feature[f][k - j];
      out[kTarget][k] = u / stroke;
      for (int s = 0; s < per; ++s) {
        const int n = k * per + s;
        const double x = loop.position(), v = loop.velocity(), a = loop.step(u);
        out[kPosition][n] = x / stroke;
        out[kVelocity][n] = v / speed;
        out[kForce][n] = a / force;
        out[kCurve][n] = a / force + v / speed;
      }
    }
    return out;
  }
};

// The cost J(q) = h sum_n (f_n(q) - P_n)^2 with f_n(q) = sum_{f,j} q_fj f0_f[n - jN], as
// 1/2 q'Hq + c'q + r. The entry of taps (f, i) and (g, j), i <= j, is
//   2h sum_{n < T - jN} f0_f[n + (j - i) N] f0_g[n]:
// for each feature pair and lag, one running sum read at the ends T - jN, from the largest j.
void cost_terms(const AxisProblem& p, DenseQp& qp) {
  const int T = p.steps, N = p.per, F = p.features(), V = p.variables();
  qp.H.setZero(V, V);
  qp.c.setZero(V);
  for (int f = 0; f < F; ++f)
    for (int g = 0; g < F; ++g)
      for (int lag = 0; lag < p.taps[g]; ++lag) {
        const std::vector<double>&a = p.f0[f], &b = p.f0[g];
        double sum = 0.0;
        int n = 0;
        for (int j = std::min(p.taps[g] - 1, lag + p.taps[f] - 1); j >= lag; --j) {
          const int end = std::max(0, T - j * N);
          for (; n < end; ++n) sum += b[n] * a[n + lag * N];
          const int row = p.offset[f] + j - lag, col = p.offset[g] + j;
          qp.H(row, col) = qp.H(col, row) = 2.0 * p.h * sum;
        }
      }
  for (int f = 0; f < F; ++f)
    for (int j = 0; j < p.taps[f]; ++j) {
      double sum = 0.0;
      for (int n = 0; n + j * N < T; ++n) sum += p.push[n + j * N] * p.f0[f][n];
      qp.c[p.offset[f] + j] = -2.0 * p.h * sum;
    }
  double energy = 0.0;
  for (double v : p.push) energy += v * v;
  qp.r = p.h * energy;
}

AxisProblem make_problem(const TorsoConfig& torso, int axis, const std::vector<Push>& pushes, double length_s,
                         const ReflexOptions& o, int per) {
  AxisProblem p;
  p.per = per;
  p.h = torso.step_s;
  p.steps = static_cast<int>(std::lround(length_s / torso.step_s)) / per * per;
  const ActuatorConfig& act = torso.actuator[axis];
  p.stroke = act.stroke_m, p.speed = act.max_speed_mps, p.force = act.max_force_N;
  p.carried = axis == 1 ? torso.mass[axis] * torso.gravity : 0.0;
  p.fraction = o.limit_fraction;
  if (!(p.carried < p.force * p.fraction))
    throw std::invalid_argument(cat("reflex: the ", "xyz"[axis], " motor's ", p.force * p.fraction,
                                    " N (within limit_fraction) cannot even carry its mass's ", p.carried,
                                    " N"));

  // The pushes as the plant applies them, at the start of each physics step.
  p.push.assign(p.steps, 0.0);
  for (const Push& push : pushes) {
    if (static_cast<int>(push.axis) != axis) continue;
    const int first = std::max(0, static_cast<int>(std::floor(push.start_s / p.h)) - 1);
    const int last = std::min(p.steps - 1, static_cast<int>(std::ceil(push.end_s() / p.h)) + 1);
    for (int n = first; n <= last; ++n) p.push[n] += push.force_at(n * p.h);
  }
  const int periods = p.steps / per;
  std::vector<double> d(periods, 0.0);
  for (int k = 1; k < periods; ++k) {
    double sum = 0.0;
    for (int s = 0; s < per; ++s) sum += p.push[(k - 1) * per + s];
    d[k] = -sum / per;
  }
  const int features = reflex_features(o);
  p.feature.assign(features, std::vector<double>(periods));
  p.f0.assign(features, std::vector<double>(p.steps));
  p.x0 = p.v0 = p.f0;
  for (int f = 0; f < features; ++f) {
    p.taps.push_back(reflex_taps(o, f));
    p.offset.push_back(f == 0 ? 0 : p.offset[f - 1] + p.taps[f - 1]);
  }
  {
    ReflexFeatures bank(o);
    std::vector<double> phi(features);
    for (int k = 0; k < periods; ++k) {
      bank.push(d[k], phi.data());
      for (int f = 0; f < features; ++f) p.feature[f][k] = phi[f];
    }
  }
  for (int f = 0; f < features; ++f) {
    LinearAxisLoop loop(torso, axis);
    for (int n = 0; n < p.steps; ++n) {
      p.x0[f][n] = loop.position(), p.v0[f][n] = loop.velocity();
      p.f0[f][n] = loop.step(p.feature[f][n / per]);
    }
  }
  return p;
}

int steps_per_period(const TorsoConfig& torso, const ReflexOptions& options) {
  const double ratio = options.period_s / torso.step_s;
  if (std::abs(ratio - std::round(ratio)) > 1e-9 * ratio || ratio < 1 - 1e-9)
    throw std::invalid_argument(cat("reflex period ", options.period_s,
                                    " s: not a whole number of physics steps (", torso.step_s, " s)"));
  return static_cast<int>(std::lround(ratio));
}

ReflexCertificate design_axis(const TorsoConfig& torso, int axis, const std::vector<Push>& pushes,
                              double length_s, const ReflexOptions& o, int per,
                              std::vector<double>& taps_out) {
  const AxisProblem p = make_problem(torso, axis, pushes, length_s, o, per);
  ReflexCertificate cert;
  DenseQp qp;
  cost_terms(p, qp);
  cert.none_cost = qp.r;
  taps_out.assign(p.variables(), 0.0);
  if (qp.r == 0.0) {  // no push on this axis: nothing to do, and holding is optimal
    cert.status = "no pushes";
    return cert;
  }
  const int vars = p.variables();
  qp.A.resize(0, vars);
  qp.lo.resize(0);
  qp.hi.resize(0);
  // The features can be nearly dependent (a saturation level the pushes never reach); a
  // ridge of 1e-12 of H's scale keeps it positive definite without moving the optimum.
  qp.H.diagonal().array() += 1e-12 * qp.H.diagonal().maxCoeff();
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
          // The run's worst step among those not yet held (a held one is already a row).
          worst = std::max(worst, excess);
          if (excess > best_excess && !held.count({kind, static_cast<int>(i)}))
            best_excess = excess, best = static_cast<int>(i);
          continue;
        }
        if (best >= 0) held.insert({kind, best}), added.push_back({kind, best});
        best = -1, best_excess = 0.0;
      }
    }
    cert.primal_residual = worst;
    if (added.empty()) break;
    const int old_rows = static_cast<int>(qp.A.rows()), rows = old_rows + static_cast<int>(added.size());
    qp.A.conservativeResize(rows, vars);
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
    if (s.q.size() != vars || !s.q.allFinite()) break;
    q = s.q;
    y = s.y;
  }
  // What the solver leaves above a limit (Ipopt's tolerance, where polishing could not make
  // the active rows exact): q = 0 is strictly inside every limit and the rows are linear in q,
  // so shrinking q towards it by the largest excess ratio lands exactly within all of them.
  {
    const auto values = p.values(q, torso, axis);
    double shrink = 1.0;
    for (int kind = 0; kind < kKinds; ++kind) {
      const auto [lo, hi] = p.bounds(static_cast<RowKind>(kind));
      for (double v : values[kind]) {
        if (v > hi) shrink = std::min(shrink, hi / v);
        if (v < lo) shrink = std::min(shrink, lo / v);
      }
    }
    if (shrink < 1.0) {
      q *= shrink * (1.0 - 1e-15);
      cert.primal_residual = 0.0;
      const auto shrunk = p.values(q, torso, axis);
      for (int kind = 0; kind < kKinds; ++kind) {
        const auto [lo, hi] = p.bounds(static_cast<RowKind>(kind));
        for (double v : shrunk[kind])
          cert.primal_residual = std::max(cert.primal_residual, std::max(v - hi, lo - v));
      }
    }
  }
  cert.rows = static_cast<int>(qp.A.rows());
  cert.cost = qp.cost(q);
  cert.lower_bound =
      y.size() == qp.A.rows() ? qp.dual_bound(y) : qp.dual_bound(Eigen::VectorXd::Zero(qp.A.rows()));
  for (int v = 0; v < vars; ++v) taps_out[v] = q[v];
  return cert;
}

}  // namespace

namespace {
int periods_of(double seconds, double period) {
  return std::max(0, static_cast<int>(std::lround(seconds / period)));
}
int tail_blocks(const ReflexOptions& o) {
  const int block = std::max(1, periods_of(o.tail_block_s, o.period_s));
  return periods_of(o.tail_s, o.period_s) / block;
}
}  // namespace

int reflex_features(const ReflexOptions& o) {
  return 1 + static_cast<int>(o.saturations_N.size() + o.impulse_levels_Ns.size() + o.admittances.size()) +
         tail_blocks(o);
}

int reflex_taps(const ReflexOptions& o, int feature) {
  const int short_memory = 1 + static_cast<int>(o.saturations_N.size() + o.impulse_levels_Ns.size());
  return feature < short_memory ? std::max(1, static_cast<int>(std::lround(o.memory_s / o.period_s))) : 1;
}

std::vector<Admittance> ReflexOptions::admittance_bank() {
  std::vector<Admittance> bank;
  for (double m : {2.0, 6.0})
    for (double b : {10.0, 40.0})
      for (double k : {10.0, 50.0, 200.0}) bank.push_back({m, b, k});
  return bank;
}

ReflexFeatures::ReflexFeatures(const ReflexOptions& options)
    : options_(options),
      window_(std::max(1, static_cast<int>(std::lround(options.impulse_window_s / options.period_s))), 0.0),
      x_(options.admittances.size(), 0.0),
      v_(options.admittances.size(), 0.0),
      memory_(std::max(1, periods_of(options.memory_s, options.period_s))),
      block_(std::max(1, periods_of(options.tail_block_s, options.period_s))),
      blocks_(tail_blocks(options)) {
  sums_.assign(memory_ + block_ * blocks_ + 1, 0.0);
}

void ReflexFeatures::reset() {
  std::fill(window_.begin(), window_.end(), 0.0);
  std::fill(x_.begin(), x_.end(), 0.0);
  std::fill(v_.begin(), v_.end(), 0.0);
  std::fill(sums_.begin(), sums_.end(), 0.0);
  impulse_ = 0.0;
  count_ = 0;
}

void ReflexFeatures::push(double d, double* out) {
  const double T = options_.period_s;
  impulse_ += T * (d - window_[count_ % window_.size()]);
  window_[count_ % window_.size()] = d;
  // S_k = sum_{i <= k} d_i; the block from lag a to lag b (exclusive) is S_{k-a} - S_{k-b}.
  const std::uint64_t R = sums_.size();
  const double previous = count_ > 0 ? sums_[(count_ - 1) % R] : 0.0;
  sums_[count_ % R] = previous + d;
  auto sum_at = [&](std::uint64_t lag) { return lag <= count_ ? sums_[(count_ - lag) % R] : 0.0; };
  ++count_;
  int f = 0;
  out[f++] = d;
  for (double c : options_.saturations_N) out[f++] = std::clamp(d, -c, c);
  for (double c : options_.impulse_levels_Ns) out[f++] = std::clamp(impulse_, -c, c);
  for (std::size_t i = 0; i < options_.admittances.size(); ++i) {
    // The push is minus the estimate: the virtual mass moves with it.
    const Admittance& l = options_.admittances[i];
    v_[i] += T * (-d - l.damping_Ns_per_m * v_[i] - l.stiffness_N_per_m * x_[i]) / l.mass_kg;
    x_[i] += T * v_[i];
    out[f++] = x_[i];
  }
  for (int b = 0; b < blocks_; ++b) {
    const std::uint64_t from = memory_ + static_cast<std::uint64_t>(b) * block_;
    out[f++] = sum_at(from) - sum_at(from + block_);
  }
}

void ReflexOptions::validate() const {
  if (!(std::isfinite(tail_s) && tail_s >= 0 && tail_s <= 10.0))
    throw std::invalid_argument(cat("reflex.tail_s = ", tail_s, ": must lie in [0, 10] s"));
  if (!(std::isfinite(tail_block_s) && tail_block_s >= period_s && tail_block_s <= 10.0))
    throw std::invalid_argument(
        cat("reflex.tail_block_s = ", tail_block_s, ": must lie in [", period_s, ", 10] s"));
  for (const Admittance& l : admittances)
    if (!(std::isfinite(l.mass_kg) && l.mass_kg > 0 && std::isfinite(l.damping_Ns_per_m) &&
          l.damping_Ns_per_m >= 0 && std::isfinite(l.stiffness_N_per_m) && l.stiffness_N_per_m >= 0))
      throw std::invalid_argument(cat("reflex.admittances: mass ", l.mass_kg, ", damping ",
                                      l.damping_Ns_per_m, ", stiffness ", l.stiffness_N_per_m,
                                      ": need mass > 0, the others >= 0"));
  if (saturations_N.size() + impulse_levels_Ns.size() > 16 || admittances.size() > 64)
    throw std::invalid_argument("reflex: at most 16 short-memory features and 64 admittance laws");
  for (double c : impulse_levels_Ns)
    if (!(std::isfinite(c) && c > 0))
      throw std::invalid_argument(cat("reflex.impulse_levels_Ns: ", c, ": every level must be > 0"));
  if (!(std::isfinite(impulse_window_s) && impulse_window_s >= period_s && impulse_window_s <= 10.0))
    throw std::invalid_argument(
        cat("reflex.impulse_window_s = ", impulse_window_s, ": must lie in [", period_s, ", 10] s"));
  for (double c : saturations_N)
    if (!(std::isfinite(c) && c > 0))
      throw std::invalid_argument(cat("reflex.saturations_N: ", c, ": every level must be > 0"));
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

ReflexEvaluation evaluate_reflex_filter(const TorsoConfig& torso, const std::vector<Push>& pushes,
                                        double length_s, const ReflexOptions& options, int axis,
                                        const std::vector<double>& taps) {
  torso.validate();
  options.validate();
  const AxisProblem p =
      make_problem(torso, axis, pushes, length_s, options, steps_per_period(torso, options));
  if (static_cast<int>(taps.size()) != p.variables())
    throw std::invalid_argument(cat("reflex filter: ", taps.size(), " taps, expected ", p.variables()));
  const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(taps.data(), p.variables());
  ReflexEvaluation e;
  const auto values = p.values(q, torso, axis);
  for (int kind = 0; kind < kKinds; ++kind) {
    const auto [lo, hi] = p.bounds(static_cast<RowKind>(kind));
    for (double v : values[kind]) e.max_excess = std::max(e.max_excess, std::max(v - hi, lo - v));
  }
  // The cost from the same run: m a - P at every step.
  for (std::size_t n = 0; n < p.push.size(); ++n) {
    const double force = values[kForce][n] * p.force - p.push[n];
    e.cost += p.h * force * force;
  }
  return e;
}

ReflexDesign design_reflex(const TorsoConfig& torso, const std::vector<Push>& pushes, double length_s,
                           const ReflexOptions& options) {
  torso.validate();
  options.validate();
  if (!(std::isfinite(length_s) && length_s >= options.period_s))
    throw std::invalid_argument(cat("reflex design length ", length_s, " s: must be at least one period"));
  ReflexDesign design;
  design.options = options;
  design.steps_per_period = steps_per_period(torso, options);
  for (int axis = 0; axis < 3; ++axis)
    design.certificate[axis] =
        design_axis(torso, axis, pushes, length_s, options, design.steps_per_period, design.taps[axis]);
  return design;
}

}  // namespace robian
