// The reflex reference as controllers (reference/reflex.h): the push estimate they act on,
// the designed filter, and the admittance laws alone. The design itself is in reflex.cc.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "base/format.h"
#include "reference/reflex.h"

namespace robian {

PushEstimator::PushEstimator(const TorsoConfig& torso, int steps_per_period)
    : model_(
          {LinearAxisLoop(torso, 0, true), LinearAxisLoop(torso, 1, true), LinearAxisLoop(torso, 2, true)}),
      steps_(steps_per_period),
      weight_N_(torso.total_mass() * torso.gravity) {}

void PushEstimator::reset() {
  model_.reset_loops();
  model_.clear();
  sum_force_ = {};
  count_ = 0;
  calls_ = 0;
  sent_valid_ = false;
}

bool PushEstimator::observe(const Measurement& m, std::array<double, 3>& d) {
  if (sent_valid_) {  // the step this measurement ends, with the targets its boards had
    model_.step(m.applied_known ? m.applied : sent_.target, m.status & kStatusTickMissed);
    sent_valid_ = false;
  }
  const bool tick = calls_++ % static_cast<std::uint64_t>(steps_) == 0;
  const std::array<double, 3> force = force_less_weight(m, weight_N_);
  for (int a = 0; a < 3; ++a) sum_force_[a] += force[a];
  ++count_;
  if (!tick) return false;
  for (int a = 0; a < 3; ++a) {
    const double model = model_.steps() > 0 ? model_.sum()[a] / model_.steps() : 0.0;
    d[a] = sum_force_[a] / count_ - model;
  }
  sum_force_ = {};
  count_ = 0;
  model_.clear();
  return true;
}

void PushEstimator::sent(const Command& c) {
  sent_ = c;
  sent_valid_ = true;
}

ReflexController::ReflexController(const TorsoConfig& torso, const ReflexDesign& design)
    : estimator_(torso, design.steps_per_period), options_(design.options) {
  design.options.validate();
  const int features = reflex_features(options_);
  for (int f = 0; f < features; ++f) {
    taps_of_.push_back(reflex_taps(options_, f));
    offset_.push_back(f == 0 ? 0 : offset_[f - 1] + taps_of_[f - 1]);
  }
  const std::size_t variables = offset_.back() + taps_of_.back();
  for (int a = 0; a < 3; ++a) {
    if (design.taps[a].size() != variables)
      throw std::invalid_argument(cat("reflex design: axis ", "xyz"[a], " has ", design.taps[a].size(),
                                      " taps, its class has ", variables));
    axes_[a].taps = design.taps[a];
    axes_[a].phi.assign(variables, 0.0);
    axes_[a].now.assign(features, 0.0);
    axes_[a].bank = ReflexFeatures(options_);
    // Targets within the design's share of the stroke: inactive on the schedule it was fitted
    // on, it keeps the masses off their stops on pushes it was not (a stop is a collision).
    stroke_[a] = options_.limit_fraction * torso.actuator[a].stroke_m;
  }
  reset();
}

void ReflexController::reset() {
  estimator_.reset();
  for (AxisState& ax : axes_) {
    ax.bank.reset();
    std::fill(ax.phi.begin(), ax.phi.end(), 0.0);
  }
  command_ = Command{};
  period_index_ = 0;
}

Command ReflexController::command(const Measurement& m) {
  std::array<double, 3> estimate{};
  if (estimator_.observe(m, estimate)) {
    for (int a = 0; a < 3; ++a) {
      AxisState& ax = axes_[a];
      ax.bank.push(estimate[a], ax.now.data());
      double u = 0.0;
      for (std::size_t f = 0; f < ax.now.size(); ++f) {
        // Feature f's last taps_of_[f] values, a ring in its slice of phi.
        const std::uint64_t L = taps_of_[f];
        double* ring = ax.phi.data() + offset_[f];
        ring[period_index_ % L] = ax.now[f];
        const double* q = ax.taps.data() + offset_[f];
        for (std::uint64_t j = 0; j < L && j <= period_index_; ++j) u += q[j] * ring[(period_index_ - j) % L];
      }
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
