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
  int steps = 0, per = 10, taps = 0;  // T physics steps, N per period, L taps per feature
  double h = 0.001;
  std::vector<double> push;                  // P_n
  std::vector<std::vector<double>> feature;  // phi_f(d_k), d_k = minus the period's mean push
  // The loop's response to u = phi_f(d) at the start of each step: m a, x, v.
  std::vector<std::vector<double>> f0, x0, v0;
  double stroke = 0, speed = 0, force = 0, carried = 0, fraction = 1;

  int features() const { return static_cast<int>(feature.size()); }
  int variables() const { return features() * taps; }
  // Row (kind, i) as coefficients over (feature, tap), scaled so that its bounds are fractions.
  template <typename Row>
  void row(RowKind kind, int i, Row&& a) const {
    for (int f = 0; f < features(); ++f)
      for (int j = 0; j < taps; ++j) {
        double& out = a[f * taps + j];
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
    const double offset = kind == kForce || kind == kCurve ? carried / force : 0.0;
    return {-fraction - offset, fraction - offset};
  }
  // Every row's value for the filter q, by running the linear loop on u = sum_f q_f * phi_f(d).
  std::array<std::vector<double>, kKinds> values(const Eigen::VectorXd& q, const TorsoConfig& torso,
                                                 int axis) const {
    std::array<std::vector<double>, kKinds> out;
    for (auto& v : out) v.resize(steps);
    out[kTarget].resize(steps / per);
    LinearAxisLoop loop(torso, axis);
    for (int k = 0; k < steps / per; ++k) {
      double u = 0.0;
      for (int f = 0; f < features(); ++f)
        for (int j = 0; j < taps && j <= k; ++j) u += q[f * taps + j] * feature[f][k - j];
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
// 1/2 q'Hq + c'q + r. An entry of H depends on the two features and the lag between the taps,
// up to the end of the schedule: one running sum per feature pair and lag.
void cost_terms(const AxisProblem& p, DenseQp& qp) {
  const int L = p.taps, T = p.steps, N = p.per, F = p.features();
  qp.H.setZero(F * L, F * L);
  qp.c.setZero(F * L);
  for (int f = 0; f < F; ++f)
    for (int g = 0; g < F; ++g)
      for (int lag = 0; lag < L; ++lag) {
        // H_{(f, j-lag), (g, j)} = 2h sum_{n < T - jN} f0_f[n + lag N] f0_g[n], read at the ends
        // T - jN from the largest j down.
        const std::vector<double>&a = p.f0[f], &b = p.f0[g];
        double sum = 0.0;
        int n = 0;
        for (int j = L - 1; j >= lag; --j) {
          const int end = std::max(0, T - j * N);
          for (; n < end; ++n) sum += b[n] * a[n + lag * N];
          const int row = f * L + j - lag, col = g * L + j;
          qp.H(row, col) = qp.H(col, row) = 2.0 * p.h * sum;
        }
      }
  for (int f = 0; f < F; ++f)
    for (int j = 0; j < L; ++j) {
      double sum = 0.0;
      for (int n = 0; n + j * N < T; ++n) sum += p.push[n + j * N] * p.f0[f][n];
      qp.c[f * L + j] = -2.0 * p.h * sum;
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
  p.taps = std::max(1, static_cast<int>(std::lround(o.memory_s / o.period_s)));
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
  const int window = std::max(1, static_cast<int>(std::lround(o.impulse_window_s / o.period_s)));
  std::vector<double> impulse(periods, 0.0);  // the estimate's impulse over the last window (N s)
  for (int k = 0; k < periods; ++k)
    impulse[k] = (k > 0 ? impulse[k - 1] : 0.0) + o.period_s * (d[k] - (k >= window ? d[k - window] : 0.0));
  for (int f = 0; f < features; ++f) {
    for (int k = 0; k < periods; ++k) p.feature[f][k] = reflex_feature(o, f, d[k], impulse[k]);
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
      for (int kind = 0; kind < kKinds; ++kind) {
        const auto [lo, hi] = p.bounds(static_cast<RowKind>(kind));
        for (double v : p.values(q, torso, axis)[kind])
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

int reflex_features(const ReflexOptions& o) {
  return 1 + static_cast<int>(o.saturations_N.size() + o.impulse_levels_Ns.size());
}

double reflex_feature(const ReflexOptions& o, int f, double d, double impulse) {
  if (f == 0) return d;
  const int s = static_cast<int>(o.saturations_N.size());
  if (f <= s) return std::clamp(d, -o.saturations_N[f - 1], o.saturations_N[f - 1]);
  const double c = o.impulse_levels_Ns[f - 1 - s];
  return std::clamp(impulse, -c, c);
}

void ReflexOptions::validate() const {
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

PushEstimator::PushEstimator(const TorsoConfig& torso, int steps_per_period)
    : model_{LinearAxisLoop(torso, 0), LinearAxisLoop(torso, 1), LinearAxisLoop(torso, 2)},
      steps_(steps_per_period),
      weight_N_(torso.total_mass() * torso.gravity) {}

void PushEstimator::reset() {
  for (auto& m : model_) m.reset();
  sum_force_ = sum_model_ = {};
  count_ = count_model_ = 0;
  calls_ = 0;
}

bool PushEstimator::observe(const Measurement& m, std::array<double, 3>& d) {
  const bool tick = calls_++ % static_cast<std::uint64_t>(steps_) == 0;
  for (int a = 0; a < 3; ++a) sum_force_[a] += m.wrench.force[a] - (a == 1 ? weight_N_ : 0.0);
  ++count_;
  if (!tick) return false;
  for (int a = 0; a < 3; ++a) {
    const double model = count_model_ > 0 ? sum_model_[a] / count_model_ : 0.0;
    d[a] = sum_force_[a] / count_ - model;
  }
  sum_force_ = sum_model_ = {};
  count_ = count_model_ = 0;
  return true;
}

void PushEstimator::sent(const Command& c) {
  // The model steps with the targets the plant is about to get, as the boards will.
  for (int a = 0; a < 3; ++a) sum_model_[a] += model_[a].step(c.target[a]);
  ++count_model_;
}

ReflexController::ReflexController(const TorsoConfig& torso, const ReflexDesign& design)
    : estimator_(torso, design.steps_per_period),
      options_(design.options),
      features_(reflex_features(design.options)) {
  for (int a = 0; a < 3; ++a) {
    axes_[a].taps = design.taps[a];
    const std::size_t per_feature = axes_[a].taps.size() / features_;
    if (per_feature == 0 || axes_[a].taps.size() % features_ != 0)
      throw std::invalid_argument(cat("reflex design: axis ", a, " has ", axes_[a].taps.size(),
                                      " taps, not a whole number per feature (", features_, ")"));
    axes_[a].phi.assign(axes_[a].taps.size(), 0.0);
    axes_[a].d.assign(
        std::max(1, static_cast<int>(std::lround(options_.impulse_window_s / options_.period_s))), 0.0);
    stroke_[a] = torso.actuator[a].stroke_m;
  }
  reset();
}

void ReflexController::reset() {
  estimator_.reset();
  for (Axis& ax : axes_) {
    std::fill(ax.d.begin(), ax.d.end(), 0.0);
    std::fill(ax.phi.begin(), ax.phi.end(), 0.0);
    ax.impulse = 0.0;
  }
  command_ = Command{};
  period_index_ = 0;
}

Command ReflexController::command(const Measurement& m) {
  std::array<double, 3> estimate{};
  if (estimator_.observe(m, estimate)) {
    for (int a = 0; a < 3; ++a) {
      Axis& ax = axes_[a];
      const std::size_t L = ax.phi.size() / features_, W = ax.d.size();
      const double d = estimate[a];
      ax.impulse += options_.period_s * (d - ax.d[period_index_ % W]);
      ax.d[period_index_ % W] = d;
      for (int f = 0; f < features_; ++f)
        ax.phi[f * L + period_index_ % L] = reflex_feature(options_, f, d, ax.impulse);
      double u = 0.0;
      for (int f = 0; f < features_; ++f)
        for (std::size_t j = 0; j < L && j <= period_index_; ++j)
          u += ax.taps[f * L + j] * ax.phi[f * L + (period_index_ - j) % L];
      if (std::isfinite(u)) command_.target[a] = std::clamp(u, -stroke_[a], stroke_[a]);
    }
    ++period_index_;
  }
  estimator_.sent(command_);
  return command_;
}

AdmittanceController::AdmittanceController(const TorsoConfig& torso, int steps_per_period,
                                           const std::array<Admittance, 3>& laws)
    : estimator_(torso, steps_per_period), laws_(laws), period_s_(steps_per_period * torso.step_s) {
  for (int a = 0; a < 3; ++a) {
    const Admittance& l = laws[a];
    if (!(l.mass_kg > 0 && l.damping_Ns_per_m >= 0 && l.stiffness_N_per_m >= 0))
      throw std::invalid_argument(cat("admittance law ", a, ": mass ", l.mass_kg, ", damping ",
                                      l.damping_Ns_per_m, ", stiffness ", l.stiffness_N_per_m,
                                      ": need mass > 0, the others >= 0"));
    stroke_[a] = torso.actuator[a].stroke_m;
  }
}

Command AdmittanceController::command(const Measurement& m) {
  std::array<double, 3> d{};
  if (estimator_.observe(m, d))
    for (int a = 0; a < 3; ++a) {
      const Admittance& l = laws_[a];
      // The push is minus the estimate: the virtual mass moves with it.
      v_[a] += period_s_ * (-d[a] - l.damping_Ns_per_m * v_[a] - l.stiffness_N_per_m * x_[a]) / l.mass_kg;
      x_[a] += period_s_ * v_[a];
      command_.target[a] = std::clamp(x_[a], -stroke_[a], stroke_[a]);
    }
  estimator_.sent(command_);
  return command_;
}

}  // namespace robian
