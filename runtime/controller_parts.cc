#include "runtime/controller_parts.h"

#include <algorithm>
#include <cmath>

namespace robian {

ErrorInjector::ErrorInjector(const ControllerConfig& c)
    : mode_(c.error_mode), gain_(c.error_gain), force_scale_N_(c.force_scale_N) {
  if (c.error_mode == ErrorMode::kSensitivity) {
    weights_ = loop_sensitivity(c);
    lookahead_ = static_cast<int>(weights_.size()) - 1;
  } else {
    weights_ = {1.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    lookahead_ = 0;
  }
}

double ErrorInjector::error(int j, std::uint64_t step, const ForceRing& force) const {
  if (mode_ == ErrorMode::kClosedLoop) return force[step % kSlots][j] / force_scale_N_;
  double e = 0.0;
  for (int l = 0; l <= lookahead_; ++l) e += weights_[l] * force[(step + 1 + l) % kSlots][j];
  return e * gain_[j];
}

FallbackGuard::FallbackGuard(const ControllerConfig& c, const Parameters& initial)
    : window_steps_(c.guard_window_s > 0
                        ? std::max(1, static_cast<int>(std::lround(c.guard_window_s / c.spec.dt)))
                        : 0),
      revert_above_(c.guard_revert_above),
      force_scale_N_(c.force_scale_N),
      best_(initial) {}

FallbackGuard::Judged FallbackGuard::add(const std::array<double, 9>& costs, const Parameters& current,
                                         bool holding) {
  Judged out;
  for (int a = 0; a < 3; ++a) {
    cost_[a] += costs[a];
    none_[a] += costs[3 + a];
    encoder_none_[a] += costs[6 + a];
  }
  if (++steps_ < window_steps_) return out;
  if (!holding) {
    // A model that is wrong where the network acts (a link's delay it does not know) counts the
    // network's own force as pushes: the encoders' estimate, which needs no model, bounds it.
    for (int a = 0; a < 3; ++a) none_[a] = std::min(none_[a], encoder_none_[a]);
    // Each axis is judged only when its stretch had pushes to speak of: an estimated no-control
    // RMS force above 0.5 N. The window's ratio is its worst judged axis's.
    const double floor = 0.25 / (force_scale_N_ * force_scale_N_) * steps_;
    double ratio = -1.0;
    for (int a = 0; a < 3; ++a)
      if (none_[a] > floor) ratio = std::max(ratio, cost_[a] / none_[a]);
    if (ratio >= 0.0) {
      out.judged = true;
      out.ratio = ratio;
      if (ratio > revert_above_) {
        revert_pending_ = true;
        if (reverted_) best_ratio_ = std::numeric_limits<double>::infinity();  // best() did not hold
      } else if (reverted_ = false; ratio < best_ratio_) {
        best_ratio_ = ratio;
        best_ = current;  // same size: no allocation
        out.new_best = true;
      }
    }
  }
  cost_ = none_ = encoder_none_ = {};
  steps_ = 0;
  return out;
}

FallbackGuard::Verdict FallbackGuard::take() {
  if (!revert_pending_) return Verdict::kNone;
  revert_pending_ = false;
  // No set has been better than the limit, the initial one included: hold at neutral.
  reverted_ = best_ratio_ <= revert_above_;
  return reverted_ ? Verdict::kRevert : Verdict::kHold;
}

void FallbackGuard::restart(const Parameters& p) {
  best_ = p;
  reverted_ = false;
  best_ratio_ = std::numeric_limits<double>::infinity();
}

const Parameters& ParameterAverage::add(const Parameters& p) {
  if (!(updates_ > 0)) return p;
  ++count_;
  const double alpha = std::max(1.0 / updates_, 1.0 / static_cast<double>(count_));
  average_.flat() += alpha * (p.flat() - average_.flat());
  return average_;
}

}  // namespace robian
