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
  z_.setZero(d, max_window);
  delta_.setZero(d, max_window);
  carry_.setZero(d);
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
  for (int i = 0; i < w; ++i) {
    const int age = w - 1 - i;  // column 0 is the oldest step
    y_prev_.col(i) = history.y_prev(age);
    f_.col(i) = history.f(age);
    e_.col(i) = history.errors(age);
    step_version_[i] = history.version(age);
  }
  window_ = w;
  return true;
}

LearnOutcome TdbpttLearner::backpropagate_costs() {
  const int d = spec_.topology.driven();
  const int m = spec_.topology.outputs;
  const double dt = spec_.dt;
  for (int i = 0; i < window_; ++i) {
    step_params_[i] = find(step_version_[i]);
    if (step_params_[i] == nullptr) return LearnOutcome::kMissingParameters;
  }

  carry_.setZero();  // nothing flows back from after the newest step
  for (int i = window_ - 1; i >= 0; --i) {
    const Parameters& p = *step_params_[i];
    const auto s = dt / p.tau().tail(d).array();
    // eq. 15: Z = Z^1 + Z^3 (carried from step i+1) + Z^2 = dt * e on the outputs (B2).
    z_.col(i) = carry_;
    z_.col(i).tail(m) += dt * e_.col(i);
    // Z_k S_k f'(x_k), the factor every later term shares.
    const auto fx = f_.col(i).array();
    if (spec_.activation == Activation::kTanh)
      delta_.col(i).array() = z_.col(i).array() * s * (1.0 - fx * fx);
    else
      delta_.col(i).array() = z_.col(i).array() * s * (fx * (1.0 - fx));
    if (i > 0) {
      // B1: sum_k Z_k(t) S_k f'(x_k) w_jk, through the weights of the step that consumed y(t-1);
      // B3: Z_j(t) (1 - S_j), through the neuron's own leak.
      carry_.noalias() = p.weights().bottomRightCorner(d, d) * delta_.col(i);
      carry_.array() += (1.0 - s) * z_.col(i).array();
    }
  }
  return LearnOutcome::kApplied;
}

void TdbpttLearner::compute_gradient() {
  const int d = spec_.topology.driven();
  const int m = spec_.topology.outputs;
  const double dt = spec_.dt;
  const int w = window_;

  gradient_.flat().setZero();
  // eq. 12: dE/dw_jk = sum_t S_k Z_k(t) f'(x_k) y_j(t-1). Weights into inputs do not exist.
  gradient_.weights().rightCols(d).noalias() = y_prev_.leftCols(w) * delta_.leftCols(w).transpose();
  // eq. 13: dE/db_k = sum_t S_k Z_k(t) f'(x_k).
  gradient_.bias().tail(d) = delta_.leftCols(w).rowwise().sum();
  // eq. 14: dE/dT_k = -(S_k^2 / dt) sum_t Z_k(t) (f(x_k) - y_k(t-1)); and E itself (eq. 9).
  loss_ = 0.0;
  auto grad_tau = gradient_.tau().tail(d).array();
  for (int i = 0; i < w; ++i) {
    const auto s = dt / step_params_[i]->tau().tail(d).array();
    const auto leak = f_.col(i).array() - y_prev_.col(i).tail(d).array();
    grad_tau -= (s * s / dt) * z_.col(i).array() * leak;
    const auto y_out = (s * f_.col(i).array() + (1.0 - s) * y_prev_.col(i).tail(d).array()).tail(m);
    loss_ += dt * (e_.col(i).array() * y_out).sum();
  }
}

LearnOutcome TdbpttLearner::update(LearnReport* report) {
  const int d = spec_.topology.driven();
  const LearnerSettings& ls = settings_;
  auto reject = [&] {
    ++rejected_;
    if (report) report->outcome = LearnOutcome::kRejectedNonFinite;
    return LearnOutcome::kRejectedNonFinite;
  };

  // Only the parameter kinds being learnt count towards the norm and the step.
  const Parameters& g = gradient_;
  if (!g.flat().allFinite()) return reject();
  const double norm_sq = (ls.learn_weights ? g.weights().squaredNorm() : 0.0) +
                         (ls.learn_bias ? g.bias().squaredNorm() : 0.0) +
                         (ls.learn_tau ? g.tau().squaredNorm() : 0.0);
  const double norm = std::sqrt(norm_sq);
  if (!std::isfinite(norm)) return reject();
  const bool clip = ls.clip_norm > 0.0 && norm > ls.clip_norm;
  const double step = clip ? ls.eta * ls.clip_norm / norm : ls.eta;

  // eq. 10 into a candidate, published as the next version only if all of it is sound.
  const Parameters& now = parameters();
  candidate_.flat() = now.flat();
  if (ls.learn_weights) candidate_.weights() -= step * g.weights();
  if (ls.learn_bias) candidate_.bias() -= step * g.bias();
  if (ls.learn_tau) {
    candidate_.tau() -= step * g.tau();
    // T_j >= dt keeps S_j in ]0, 1] (eq. 7); inputs' entries are unused and left alone.
    candidate_.tau().tail(d) = candidate_.tau().tail(d).cwiseMax(spec_.dt).cwiseMin(ls.tau_max);
  }
  if (!candidate_.flat().allFinite()) return reject();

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
