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

void FallbackGuard::report_trip() {
  revert_pending_ = true;
  if (reverted_) best_ratio_ = std::numeric_limits<double>::infinity();  // best() did not hold
  // The window under way was the oscillating set's: the set put back is judged on its own.
  cost_ = none_ = encoder_none_ = {};
  steps_ = 0;
}

void FallbackGuard::restart(const Parameters& p) {
  best_ = p;
  reverted_ = false;
  best_ratio_ = std::numeric_limits<double>::infinity();
}

void FallbackGuard::retry(const Parameters& p) {
  restart(p);
  revert_pending_ = false;
  cost_ = none_ = encoder_none_ = {};
  steps_ = 0;
}

const Parameters& ParameterAverage::add(const Parameters& p) {
  if (!(updates_ > 0)) return p;
  ++count_;
  const double alpha = std::max(1.0 / updates_, 1.0 / static_cast<double>(count_));
  average_.flat() += alpha * (p.flat() - average_.flat());
  return average_;
}

OscillationWatch::OscillationWatch(const ControllerConfig& config) {
  if (!(config.oscillation_s > 0)) return;
  const double dt = config.spec.dt;
  slice_steps_ = std::max(2, static_cast<int>(std::lround(kSlice_s / dt)));
  probe_steps_ = std::max(2, static_cast<int>(std::lround(kProbe_s / dt)));
  needed_slices_ = std::max(1, static_cast<int>(std::lround(config.oscillation_s / kSlice_s)));
  level_N_ = config.oscillation_N;
}

void OscillationWatch::start_over() noexcept {
  above_ = {};
  size_ = {};
  steps_ = active_slices_ = probe_left_ = 0;
}

void OscillationWatch::restart() noexcept {
  known_ = false;
  start_over();
}

OscillationWatch::Action OscillationWatch::add(const std::array<double, 3>& force, bool held) noexcept {
  if (!enabled()) return Action::kNone;
  if (!std::isfinite(force[0]) || !std::isfinite(force[1]) || !std::isfinite(force[2])) {
    known_ = false;  // a sensor value that is no number: no change to judge, here or next period
    return Action::kNone;
  }
  const bool known = known_;
  std::array<bool, 3> changed{};
  std::array<double, 3> change{};
  for (int a = 0; a < 3; ++a) {
    change[a] = std::abs(force[a] - last_[a]);
    changed[a] = change[a] > level_N_;
  }
  last_ = force;
  known_ = true;
  if (held) {  // nothing of the loop's own: start over once it runs again
    const bool was_probing = probing();
    start_over();
    return was_probing ? Action::kRelease : Action::kNone;
  }
  if (!known) return Action::kNone;
  const auto most = [this] { return std::max({above_[0], above_[1], above_[2]}); };
  if (probing()) {
    if (--probe_left_ < probe_steps_ / 2) {  // the probe's second half: the loop's ringing let die
      for (int a = 0; a < 3; ++a) above_[a] += changed[a];
      ++steps_;
    }
    if (probe_left_ > 0) return Action::kNone;
    const bool stopped = 2 * most() < steps_;
    above_ = {};
    size_ = {};
    steps_ = 0;
    if (stopped) return Action::kTrip;
    active_slices_ = -needed_slices_;  // the plant's own shaking: look twice as long before the next
    return Action::kRelease;
  }
  for (int a = 0; a < 3; ++a) above_[a] += changed[a], size_[a] += change[a];
  if (++steps_ < slice_steps_) return Action::kNone;
  const bool active = 2 * most() >= steps_;
  const double size = std::max({size_[0], size_[1], size_[2]}) / steps_;
  above_ = {};
  size_ = {};
  steps_ = 0;
  if (!active) {
    active_slices_ = 0;
    return Action::kNone;
  }
  if (++active_slices_ == 1) first_size_ = size;
  if (active_slices_ < needed_slices_) return Action::kNone;
  if (size < 0.5 * first_size_) {  // dying on its own: look again from the next slice
    active_slices_ = 0;
    return Action::kNone;
  }
  active_slices_ = 0;
  probe_left_ = probe_steps_;
  return Action::kProbe;
}

}  // namespace robian
