#include "engine/tdbptt.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "engine/format.h"

namespace robian {

void LearnerSettings::validate(const NetworkSpec& spec, int max_window) const {
  if (!(std::isfinite(eta) && eta > 0.0))
    throw std::invalid_argument(cat("eta (learning step) must be a finite value > 0, got ", eta));
  if (window < 1) throw std::invalid_argument(cat("window W_T must be >= 1, got ", window));
  if (window > max_window)
    throw std::invalid_argument(
        cat("window W_T = ", window, " exceeds the learner's capacity of ", max_window, " stored states"));
  if (!(std::isfinite(clip_norm) && clip_norm >= 0.0))
    throw std::invalid_argument(cat("clip_norm must be >= 0 (0 disables clipping), got ", clip_norm));
  if (!(tau_max >= spec.dt))  // also rejects NaN; +inf means no ceiling
    throw std::invalid_argument(cat("tau_max must be >= dt = ", spec.dt, ", got ", tau_max));
}

TdbpttLearner::TdbpttLearner(const NetworkSpec& spec, const Parameters& initial,
                             const LearnerSettings& settings, int max_window, int kept_versions)
    : spec_(spec), settings_(settings), max_window_(max_window) {
  spec_.validate();
  if (max_window < 1) throw std::invalid_argument(cat("max_window must be >= 1, got ", max_window));
  settings_.validate(spec_, max_window_);
  validate_parameters(spec_, initial);
  if (kept_versions == 0) kept_versions = max_window + 1;
  if (kept_versions < 2) throw std::invalid_argument(cat("kept_versions must be >= 2, got ", kept_versions));

  const int n = spec_.size();
  const int d = spec_.topology.driven();
  kept_.assign(static_cast<std::size_t>(kept_versions), Parameters(n));
  kept_version_.assign(static_cast<std::size_t>(kept_versions), ~std::uint64_t{0});
  kept_[0] = initial;
  kept_version_[0] = 0;

  y_prev_.setZero(n, max_window);
  f_.setZero(d, max_window);
  e_.setZero(spec_.topology.outputs, max_window);
  step_version_.assign(static_cast<std::size_t>(max_window), 0);
  step_params_.assign(static_cast<std::size_t>(max_window), nullptr);
  s_.setZero(d, max_window);
  z_.setZero(d, max_window);
  delta_.setZero(d, max_window);
  carry_.setZero(d);
  carry_odd_.setZero(d);
  gradient_ = Parameters(n);
  candidate_ = Parameters(n);
}

void TdbpttLearner::set_settings(const LearnerSettings& settings) {
  settings.validate(spec_, max_window_);
  settings_ = settings;
}

void TdbpttLearner::reset_parameters(const Parameters& p) {
  validate_parameters(spec_, p);
  ++version_;
  kept_[slot(version_)] = p;
  kept_version_[slot(version_)] = version_;
}

const Parameters* TdbpttLearner::find(std::uint64_t version) const {
  const int s = slot(version);
  return kept_version_[s] == version ? &kept_[s] : nullptr;
}

bool TdbpttLearner::photograph(const History& history) {
  const int w = settings_.window;
  if (history.size() < w) {
    window_ = 0;
    return false;
  }
  history.copy_newest(w, y_prev_, f_, e_, step_version_.data());
  window_ = w;
  return true;
}

LearnOutcome TdbpttLearner::backpropagate_costs() {
  const int d = spec_.topology.driven();
  const int m = spec_.topology.outputs;
  const int first_out = d - m;  // outputs' offset among the driven neurons
  const double dt = spec_.dt;
  const bool tanh = spec_.activation == Activation::kTanh;
  for (int i = 0; i < window_; ++i) {
    step_params_[i] = find(step_version_[i]);
    if (step_params_[i] == nullptr) return LearnOutcome::kMissingParameters;
    // S_j = dt / T_j of the set that produced step i (eq. 7); C reuses it.
    if (i > 0 && step_params_[i] == step_params_[i - 1])
      s_.col(i) = s_.col(i - 1);
    else
      s_.col(i) = dt / step_params_[i]->tau().tail(d).array();
  }

  // Newest to oldest. The columns are short (d neurons), so plain loops over them beat
  // chains of small Eigen expressions; the matrix-vector product stays with Eigen.
  carry_.setZero();  // nothing flows back from after the newest step
  double* __restrict carry = carry_.data();
  for (int i = window_ - 1; i >= 0; --i) {
    const double* __restrict s = s_.col(i).data();
    const double* __restrict f = f_.col(i).data();
    const double* __restrict e = e_.col(i).data();
    double* __restrict z = z_.col(i).data();
    double* __restrict delta = delta_.col(i).data();
    // eq. 15: Z = Z^1 + Z^3 (carried from step i+1) + Z^2 = dt * e on the outputs (B2).
    for (int j = 0; j < d; ++j) z[j] = carry[j];
    for (int j = 0; j < m; ++j) z[first_out + j] += dt * e[j];
    // Z_k S_k f'(x_k): the factor eq. 12, 13 and B1 share.
    if (tanh)
      for (int j = 0; j < d; ++j) delta[j] = z[j] * s[j] * (1.0 - f[j] * f[j]);
    else
      for (int j = 0; j < d; ++j) delta[j] = z[j] * s[j] * (f[j] * (1.0 - f[j]));
    if (i == 0) break;
    // B1: sum_k Z_k(t) S_k f'(x_k) w_jk, through the weights of the step that consumed
    // y(t-1); B3: Z_j(t) (1 - S_j), through the neuron's own leak.
    const auto w_driven = step_params_[i]->weights().bottomRightCorner(d, d);
    if (d <= 32) {
      // Small: column by column into two accumulators, which halves the dependent chain of
      // multiply-adds that bounds this sequential recursion.
      double* __restrict even = carry;
      double* __restrict odd = carry_odd_.data();
      for (int j = 0; j < d; ++j) even[j] = odd[j] = 0.0;
      for (int c = 0; c + 1 < d; c += 2) {
        const double* __restrict wa = w_driven.col(c).data();
        const double* __restrict wb = w_driven.col(c + 1).data();
        const double da = delta[c], db = delta[c + 1];
        for (int j = 0; j < d; ++j) {
          even[j] += da * wa[j];
          odd[j] += db * wb[j];
        }
      }
      if (d % 2) {
        const double* __restrict wa = w_driven.col(d - 1).data();
        for (int j = 0; j < d; ++j) even[j] += delta[d - 1] * wa[j];
      }
      for (int j = 0; j < d; ++j) carry[j] = even[j] + odd[j] + (1.0 - s[j]) * z[j];
    } else {
      carry_.noalias() = w_driven * delta_.col(i);
      for (int j = 0; j < d; ++j) carry[j] += (1.0 - s[j]) * z[j];
    }
  }
  return LearnOutcome::kApplied;
}

void TdbpttLearner::compute_gradient() {
  const int k = spec_.topology.inputs;
  const int d = spec_.topology.driven();
  const int m = spec_.topology.outputs;
  const double dt = spec_.dt;
  const int w = window_;

  // eq. 12: dE/dw_jk = sum_t S_k Z_k(t) f'(x_k) y_j(t-1). Weights into inputs do not exist.
  gradient_.weights().leftCols(k).setZero();
  gradient_.weights().rightCols(d).noalias() = y_prev_.leftCols(w) * delta_.leftCols(w).transpose();
  gradient_.bias().head(k).setZero();
  gradient_.tau().head(k).setZero();

  // eq. 13 and 14 and the window's E (eq. 9), one pass over the steps. Short columns again:
  // plain loops over restrict pointers, which the compiler vectorises across neurons.
  double* __restrict grad_b = gradient_.bias().tail(d).data();
  double* __restrict grad_tau = gradient_.tau().tail(d).data();
  for (int j = 0; j < d; ++j) grad_b[j] = grad_tau[j] = 0.0;
  double loss = 0.0;
  for (int i = 0; i < w; ++i) {
    const double* __restrict s = s_.col(i).data();
    const double* __restrict f = f_.col(i).data();
    const double* __restrict z = z_.col(i).data();
    const double* __restrict delta = delta_.col(i).data();
    const double* __restrict y_prev = y_prev_.col(i).data() + k;  // driven neurons' y(t-1)
    const double* __restrict e = e_.col(i).data();
    for (int j = 0; j < d; ++j) {
      grad_b[j] += delta[j];                                   // dE/db_k = sum_t S_k Z_k f'(x_k)
      grad_tau[j] -= s[j] * s[j] * z[j] * (f[j] - y_prev[j]);  // times 1/dt below
    }
    // The outputs the step produced, y = S f + (1 - S) y(t-1) (eq. 8), weighted by e.
    for (int j = 0; j < m; ++j) {
      const int o = d - m + j;
      loss += e[j] * (s[o] * f[o] + (1.0 - s[o]) * y_prev[o]);
    }
  }
  // dE/dT_k = -(S_k^2 / dt) sum_t Z_k(t) (f(x_k) - y_k(t-1)).
  for (int j = 0; j < d; ++j) grad_tau[j] /= dt;
  loss_ = dt * loss;
}

LearnOutcome TdbpttLearner::update(LearnReport* report) {
  const int d = spec_.topology.driven();
  const LearnerSettings& ls = settings_;
  auto reject = [&] {
    ++rejected_;
    if (report) report->outcome = LearnOutcome::kRejectedNonFinite;
    return LearnOutcome::kRejectedNonFinite;
  };

  // Only the parameter kinds being learnt count towards the norm and the step. A non-finite
  // entry makes the norm non-finite; a finite gradient whose norm overflows is rejected too.
  const Parameters& g = gradient_;
  const bool everything = ls.learn_weights && ls.learn_bias && ls.learn_tau;
  const double norm = everything ? g.flat().norm()
                                 : std::sqrt((ls.learn_weights ? g.weights().squaredNorm() : 0.0) +
                                             (ls.learn_bias ? g.bias().squaredNorm() : 0.0) +
                                             (ls.learn_tau ? g.tau().squaredNorm() : 0.0));
  if (!std::isfinite(norm)) return reject();
  const bool clip = ls.clip_norm > 0.0 && norm > ls.clip_norm;
  const double step = clip ? ls.eta * ls.clip_norm / norm : ls.eta;

  // eq. 10 into a candidate, published as the next version only if all of it is sound.
  const Parameters& now = parameters();
  if (everything) {
    candidate_.flat() = now.flat() - step * g.flat();
  } else {
    candidate_.flat() = now.flat();
    if (ls.learn_weights) candidate_.weights() -= step * g.weights();
    if (ls.learn_bias) candidate_.bias() -= step * g.bias();
    if (ls.learn_tau) candidate_.tau() -= step * g.tau();
  }
  // T_j >= dt keeps S_j in ]0, 1] (eq. 7); inputs' entries are unused and left alone.
  candidate_.tau().tail(d) = candidate_.tau().tail(d).cwiseMax(spec_.dt).cwiseMin(ls.tau_max);
  if (!candidate_.flat().allFinite()) return reject();  // the step itself overflowed

  version_ += 1;
  std::swap(kept_[slot(version_)], candidate_);  // swaps buffers: no allocation
  kept_version_[slot(version_)] = version_;
  ++applied_;
  if (report) {
    report->outcome = LearnOutcome::kApplied;
    report->grad_norm = norm;
    report->clipped = clip;
  }
  return LearnOutcome::kApplied;
}

LearnReport TdbpttLearner::iterate(const History& history) {
  LearnReport report;
  report.version = version_;
  if (!photograph(history)) {
    report.outcome = LearnOutcome::kShortHistory;
    return report;
  }
  if (backpropagate_costs() == LearnOutcome::kMissingParameters) {
    ++missing_;
    report.outcome = LearnOutcome::kMissingParameters;
    return report;
  }
  compute_gradient();
  report.loss = loss_;
  update(&report);
  report.version = version_;
  return report;
}

}  // namespace robian
