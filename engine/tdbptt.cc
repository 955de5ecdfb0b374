#include "engine/tdbptt.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "base/enum_names.h"
#include "base/format.h"

namespace robian {
namespace {

constexpr int kLanes = History::kLanes;
// Networks up to this many driven neurons get padded weight copies for stage B; larger ones
// use Eigen's matrix-vector kernel, whose call overhead no longer matters there.
constexpr int kSmallDriven = 32;

}  // namespace

constexpr EnumNames<StepRule, 2> kStepRules{
    "step rule", {{{StepRule::kGradient, "gradient"}, {StepRule::kNormalized, "normalized"}}}};
std::string_view to_string(StepRule rule) { return kStepRules.name(rule); }
StepRule parse_step_rule(std::string_view name) { return kStepRules.parse(name); }

void LearnerSettings::validate(const NetworkSpec& spec, int max_window) const {
  if (!(std::isfinite(eta) && eta > 0.0))
    throw std::invalid_argument(cat("eta (learning step) must be a finite value > 0, got ", eta));
  if (window < 1) throw std::invalid_argument(cat("window W_T must be >= 1, got ", window));
  if (window > max_window)
    throw std::invalid_argument(
        cat("window W_T = ", window, " exceeds the learner's capacity of ", max_window, " stored states"));
  if (!(std::isfinite(clip_norm) && clip_norm >= 0.0))
    throw std::invalid_argument(cat("clip_norm must be >= 0 (0 disables clipping), got ", clip_norm));
  if (!(eta_decay_updates >= 0.0) || !std::isfinite(eta_decay_updates))
    throw std::invalid_argument(cat("eta_decay_updates must be >= 0 (0: no decay), got ", eta_decay_updates));
  if (!(beta1 >= 0.0 && beta1 < 1.0) || !(beta2 >= 0.0 && beta2 < 1.0))
    throw std::invalid_argument(cat("beta1 and beta2 must be in [0, 1[, got ", beta1, " and ", beta2));
  if (!(tau_max >= spec.dt))  // also rejects NaN; +inf means no ceiling
    throw std::invalid_argument(cat("tau_max must be >= dt = ", spec.dt, ", got ", tau_max));
  if (!(tau_min >= 0.0 && tau_min <= tau_max))
    throw std::invalid_argument(cat("tau_min must be in [0, tau_max = ", tau_max, "], got ", tau_min));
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
  d_ = spec_.topology.driven();
  rows_ = History::padded(d_);
  const auto kept = static_cast<std::size_t>(kept_versions);
  kept_.assign(kept, Parameters(n));
  kept_version_.assign(kept, ~std::uint64_t{0});
  if (d_ <= kSmallDriven) kept_driven_w_.assign(kept, Eigen::MatrixXd::Zero(rows_, rows_));
  kept_[0] = initial;
  kept_version_[0] = 0;
  prepare_slot(0);

  size_photograph(max_window);
  carry_.setZero(rows_);
  grad_b_.setZero(rows_);
  grad_tau_.setZero(rows_);
  gradient_ = Parameters(n);
  candidate_ = Parameters(n);
  normalized_.resize(n * n + 2 * n);
}

void TdbpttLearner::size_photograph(int columns) {
  y_prev_.setZero(spec_.size(), columns);
  f_.setZero(rows_, columns);
  e_.setZero(spec_.topology.outputs, columns);
  step_version_.assign(static_cast<std::size_t>(columns), 0);
  step_slot_.assign(static_cast<std::size_t>(columns), 0);
  s_.setZero(rows_, columns);
  z_.setZero(rows_, columns);
  delta_.setZero(rows_, columns);
}

void TdbpttLearner::prepare_slot(int s) {
  if (kept_driven_w_.empty()) return;
  kept_driven_w_[s].topLeftCorner(d_, d_) = kept_[s].weights().bottomRightCorner(d_, d_);
}

void TdbpttLearner::set_loop_model(const LoopModel& model) {
  model.validate(spec_.topology);
  loop_ = model;
  // The photograph grows by the model's lags (see photograph()).
  const int columns = max_window_ + model.lags;
  size_photograph(columns);
  // Inputs' and signals' adjoints stacked, against the responses stacked the same way, so that
  // stage B's plant path is one elementwise product of two blocks per output.
  const int k = spec_.topology.inputs, m = spec_.topology.outputs;
  lambda_.setZero(k + m, columns);
  stacked_response_.resize(k + m, model.response.cols());
  stacked_response_.topRows(k) = model.response;
  stacked_response_.bottomRows(m) = model.signal_response;
  closed_loop_ = true;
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
  prepare_slot(slot(version_));
}

const Parameters* TdbpttLearner::find(std::uint64_t version) const {
  const int s = slot(version);
  return kept_version_[s] == version ? &kept_[s] : nullptr;
}

bool TdbpttLearner::photograph(const History& history) {
  // In the closed-loop mode the W_T credited steps are followed by the model's lags, so that
  // every credited output's cost is whole: the window's cost counts every force it causes
  // (cutting the response would credit the push of a target change and not its pull-back).
  const int w = settings_.window + (closed_loop_ ? loop_.lags : 0);
  if (history.size() < w) {
    window_ = 0;
    return false;
  }
  history.copy_newest(w, y_prev_, f_, e_, step_version_.data());
  window_ = w;
  return true;
}

LearnOutcome TdbpttLearner::backpropagate_costs() {
  const int d = d_, rows = rows_;
  const int m = spec_.topology.outputs;
  const int first_out = d - m;  // outputs' offset among the driven neurons
  const double dt = spec_.dt;
  const bool tanh = spec_.activation == Activation::kTanh;
  for (int i = 0; i < window_; ++i) {
    const Parameters* p = find(step_version_[i]);
    if (p == nullptr) return LearnOutcome::kMissingParameters;
    step_slot_[i] = slot(step_version_[i]);
    // S_j = dt / T_j of the set that produced step i (eq. 7); padding rows stay 0.
    if (i > 0 && step_slot_[i] == step_slot_[i - 1])
      s_.col(i) = s_.col(i - 1);
    else
      s_.col(i).head(d) = dt / p->tau().tail(d).array();
  }

  // Newest to oldest. Columns are short (d neurons), so the loops below run over whole
  // blocks of kLanes rows (the padding is zero throughout) rather than chains of small Eigen
  // expressions; the compiler turns each block into single vector instructions.
  if (closed_loop_) {  // the cost signals' adjoints dE/dc = dt r c: nothing in the network moves them
    for (int i = 0; i < window_; ++i)
      lambda_.col(i).tail(m) = dt * loop_.signal_cost.cwiseProduct(e_.col(i).head(m));
  }
  double* __restrict carry = carry_.data();
  for (int j = 0; j < rows; ++j) carry[j] = 0.0;  // nothing flows back from after the newest step
  for (int i = window_ - 1; i >= 0; --i) {
    const double* __restrict s = s_.col(i).data();
    const double* __restrict f = f_.col(i).data();
    const double* __restrict e = e_.col(i).data();
    double* __restrict z = z_.col(i).data();
    double* __restrict delta = delta_.col(i).data();
    // eq. 15: Z = Z^1 + Z^3 (carried from step i+1) + Z^2 = dt * e on the outputs (B2).
    for (int b = 0; b < rows; b += kLanes)
      for (int l = 0; l < kLanes; ++l) z[b + l] = carry[b + l];
    if (closed_loop_) {
      if (i < settings_.window) {
        // Z^2 through the plant: output j at step i moves input u at steps i+1+l, whose whole
        // cost dE/du (its own and through the network after) the later columns already hold.
        const int lags = loop_.lags;  // i + lags < window_: the photograph holds them
        for (int j = 0; j < m; ++j)
          z[first_out + j] += stacked_response_.middleCols(j * lags, lags)
                                  .cwiseProduct(lambda_.middleCols(i + 1, lags))
                                  .sum();
      }
    } else {
      for (int j = 0; j < m; ++j) z[first_out + j] += dt * e[j];
    }
    // Z_k S_k f'(x_k), the factor eq. 12, 13 and B1 share; f' from the stored f(x).
    for (int b = 0; b < rows; b += kLanes)
      for (int l = 0; l < kLanes; ++l) {
        const int j = b + l;
        const double fprime = tanh ? 1.0 - f[j] * f[j] : f[j] * (1.0 - f[j]);
        delta[j] = z[j] * s[j] * fprime;
      }
    if (closed_loop_) {
      // dE/du(i): the input's own cost, and what it does to the driven neurons at step i (eq. 6).
      const int k = spec_.topology.inputs;
      lambda_.col(i).head(k).noalias() =
          kept_[step_slot_[i]].weights().topRightCorner(k, d) * delta_.col(i).head(d);
      lambda_.col(i).head(k).array() += dt * loop_.input_cost.array() * y_prev_.col(i).head(k).array();
      if (loop_.has_limits())
        for (int j = 0; j < k; ++j) lambda_(j, i) += dt * loop_.limit_slope(j, y_prev_(j, i));
    }
    if (i == 0) break;

    // B1: sum_k Z_k(t) S_k f'(x_k) w_jk, through the weights of the step that consumed
    // y(t-1); B3: Z_j(t) (1 - S_j), through the neuron's own leak.
    if (!kept_driven_w_.empty()) {
      const Eigen::MatrixXd& w = kept_driven_w_[step_slot_[i]];
      // One block of rows at a time with the accumulators in registers; even and odd
      // columns in two of them to halve the chain of dependent multiply-adds.
      for (int b = 0; b < rows; b += kLanes) {
        double even[kLanes], odd[kLanes];
        for (int l = 0; l < kLanes; ++l) {
          even[l] = (1.0 - s[b + l]) * z[b + l];
          odd[l] = 0.0;
        }
        int c = 0;
        for (; c + 1 < d; c += 2) {
          const double* __restrict wa = w.col(c).data() + b;
          const double* __restrict wb = w.col(c + 1).data() + b;
          const double da = delta[c], db = delta[c + 1];
          for (int l = 0; l < kLanes; ++l) {
            even[l] += da * wa[l];
            odd[l] += db * wb[l];
          }
        }
        if (c < d) {
          const double* __restrict wa = w.col(c).data() + b;
          for (int l = 0; l < kLanes; ++l) even[l] += delta[c] * wa[l];
        }
        for (int l = 0; l < kLanes; ++l) carry[b + l] = even[l] + odd[l];
      }
    } else {
      const Parameters& p = kept_[step_slot_[i]];
      carry_.head(d).noalias() = p.weights().bottomRightCorner(d, d) * delta_.col(i).head(d);
      for (int j = 0; j < d; ++j) carry[j] += (1.0 - s[j]) * z[j];
    }
  }
  return LearnOutcome::kApplied;
}

void TdbpttLearner::compute_gradient() {
  const int k = spec_.topology.inputs;
  const int d = d_, rows = rows_;
  const int m = spec_.topology.outputs;
  const double dt = spec_.dt;
  const int w = window_;

  // eq. 12: dE/dw_jk = sum_t S_k Z_k(t) f'(x_k) y_j(t-1). Weights into inputs do not exist.
  gradient_.weights().leftCols(k).setZero();
  gradient_.weights().rightCols(d).noalias() = y_prev_.leftCols(w) * delta_.topLeftCorner(d, w).transpose();

  // eq. 13 and 14 and the window's E (eq. 9), one pass over the steps.
  double* __restrict grad_b = grad_b_.data();
  double* __restrict grad_tau = grad_tau_.data();
  for (int j = 0; j < rows; ++j) grad_b[j] = grad_tau[j] = 0.0;
  double loss = 0.0;
  for (int i = 0; i < w; ++i) {
    const double* __restrict s = s_.col(i).data();
    const double* __restrict f = f_.col(i).data();
    const double* __restrict z = z_.col(i).data();
    const double* __restrict delta = delta_.col(i).data();
    const double* __restrict y_prev = y_prev_.col(i).data() + k;  // driven neurons' y(t-1)
    const double* __restrict e = e_.col(i).data();
    for (int b = 0; b < rows; b += kLanes)
      for (int l = 0; l < kLanes; ++l) {
        const int j = b + l;
        grad_b[j] += delta[j];  // dE/db_k = sum_t S_k Z_k f'(x_k)
      }
    // y_prev has d driven rows (no padding): a plain loop.
    for (int j = 0; j < d; ++j) grad_tau[j] -= s[j] * s[j] * z[j] * (f[j] - y_prev[j]);
    if (closed_loop_) {  // the model's cost on the measured signals and inputs
      for (int j = 0; j < k; ++j) loss += 0.5 * loop_.input_cost[j] * y_prev_(j, i) * y_prev_(j, i);
      if (loop_.has_limits())
        for (int j = 0; j < k; ++j) loss += loop_.limit_penalty(j, y_prev_(j, i));
      for (int j = 0; j < m; ++j) loss += 0.5 * loop_.signal_cost[j] * e[j] * e[j];
      continue;
    }
    // The outputs the step produced, y = S f + (1 - S) y(t-1) (eq. 8), weighted by e.
    for (int j = 0; j < m; ++j) {
      const int o = d - m + j;
      loss += e[j] * (s[o] * f[o] + (1.0 - s[o]) * y_prev[o]);
    }
  }
  gradient_.bias().head(k).setZero();
  gradient_.bias().tail(d) = grad_b_.head(d);
  // dE/dT_k = -(S_k^2 / dt) sum_t Z_k(t) (f(x_k) - y_k(t-1)).
  gradient_.tau().head(k).setZero();
  gradient_.tau().tail(d) = grad_tau_.head(d) / dt;
  loss_ = dt * loss;
}

LearnOutcome TdbpttLearner::update(LearnReport* report) {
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
  const double eta = current_eta();
  const double step = clip ? eta * ls.clip_norm / norm : eta;

  // eq. 10 into a candidate, published as the next version only if all of it is sound.
  const Parameters& now = parameters();
  if (ls.step_rule == StepRule::kNormalized) {
    // The moments see the (clipped) gradient; the kinds not learnt keep a zero step.
    const double c = clip ? ls.clip_norm / norm : 1.0;
    normalized_.apply(now.flat(), c * g.flat(), eta, ls.beta1, ls.beta2, candidate_.flat());
    if (!ls.learn_weights) candidate_.weights() = now.weights();
    if (!ls.learn_bias) candidate_.bias() = now.bias();
    if (!ls.learn_tau) candidate_.tau() = now.tau();
    // Entries that do not exist (into the inputs) have zero moments: 0 / eps keeps them 0.
  } else if (everything) {
    candidate_.flat() = now.flat() - step * g.flat();
  } else {
    candidate_.flat() = now.flat();
    if (ls.learn_weights) candidate_.weights() -= step * g.weights();
    if (ls.learn_bias) candidate_.bias() -= step * g.bias();
    if (ls.learn_tau) candidate_.tau() -= step * g.tau();
  }
  // T_j >= dt keeps S_j in ]0, 1] (eq. 7); inputs' entries are unused and left alone.
  candidate_.tau().tail(d_) =
      candidate_.tau().tail(d_).cwiseMax(std::max(spec_.dt, ls.tau_min)).cwiseMin(ls.tau_max);
  // The step itself may overflow: x * 0 is 0 for every finite x and NaN otherwise.
  if (std::isnan((candidate_.flat().array() * 0.0).sum())) return reject();

  version_ += 1;
  const int s = slot(version_);
  std::swap(kept_[s], candidate_);  // swaps buffers: no allocation
  kept_version_[s] = version_;
  prepare_slot(s);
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
