// Force statistics from the 1 kHz sensor: RMS and peak per axis (less the trunk's weight:
// force_less_weight), with a learning curve in windows of fixed length. Shared by the experiment
// and its references.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <vector>

#include "plant/pushes.h"
#include "runtime/experiment_report.h"

namespace robian {

struct ForceAccumulator {
  double weight = 0.0;
  double window_s = 10.0;
  std::array<double, 3> sum_sq{}, peak{};
  long count = 0;
  // learning curve
  std::array<double, 3> window_sq{};
  long window_count = 0;
  double window_end = 0.0;
  std::vector<double> curve_t;
  std::array<std::vector<double>, 3> curve;
  // A robot with feet: its stance through the stage.
  std::optional<BalanceFigures> balance;
  std::uint32_t falls_before = 0;
  double start_time = 0.0, last_time = 0.0;
  // The stage's pushes, by start, their clock `push_origin` behind the plant's: a fall is told by
  // the push that began last before it.
  const std::vector<Push>* pushes = nullptr;
  double push_origin = 0.0;
  static constexpr std::size_t kFallsKept = 1000;
  std::vector<double> fall_times_s = reserved<double>();
  std::vector<int> fall_pushes = reserved<int>();
  template <typename T>
  static std::vector<T> reserved() {
    std::vector<T> v;
    v.reserve(kFallsKept);
    return v;
  }

  void add(const Measurement& m) {
    if (m.stance.known) add_stance(m);
    const std::array<double, 3> force = force_less_weight(m, weight);
    for (int a = 0; a < 3; ++a) {
      const double f = force[a];
      sum_sq[a] += f * f;
      peak[a] = std::max(peak[a], std::abs(f));
      window_sq[a] += f * f;
    }
    ++count;
    ++window_count;
  }
  void add_stance(const Measurement& m) {
    const Stance& s = m.stance;
    if (!balance) {
      balance.emplace();
      falls_before = s.falls;
      start_time = last_time = m.time;
    }
    BalanceFigures& b = *balance;
    const double dt = std::max(0.0, m.time - last_time);
    last_time = m.time;
    // (A plant reset within the stage counts its falls afresh: none of them is new here.)
    const std::uint64_t falls = s.falls >= falls_before ? s.falls - falls_before : b.falls;
    while (b.falls < falls) {
      if (b.falls == 0) b.first_fall_s = m.time - start_time;
      ++b.falls;
      // Kept within the reserve: the hook may run on the propagation thread, which never allocates.
      if (fall_times_s.size() < kFallsKept) {
        fall_times_s.push_back(m.time - start_time);
        fall_pushes.push_back(push_before(m.time - push_origin));
      }
    }
    if (s.fallen) {
      b.fallen_s += dt;
      return;
    }
    b.min_margin_m = std::min(b.min_margin_m, s.margin_m);
    if (s.bearing != 3) b.lifted_s += dt;
    if (s.sliding != 0) b.sliding_s += dt;
  }
  int push_before(double t) const {
    if (!pushes) return -1;
    const auto after = std::upper_bound(pushes->begin(), pushes->end(), t,
                                        [](double at, const Push& p) { return at < p.start_s; });
    return static_cast<int>(after - pushes->begin()) - 1;
  }
  // Closes the current learning-curve window at time t.
  void close_window(double t) {
    if (window_count == 0) return;
    curve_t.push_back(t);
    for (int a = 0; a < 3; ++a) {
      curve[a].push_back(std::sqrt(window_sq[a] / static_cast<double>(window_count)));
      window_sq[a] = 0.0;
    }
    window_count = 0;
  }
  ForceFigures figures() const {
    ForceFigures f;
    for (int a = 0; a < 3; ++a) {
      f.rms[a] = count ? std::sqrt(sum_sq[a] / static_cast<double>(count)) : 0.0;
      f.peak[a] = peak[a];
    }
    f.balance = balance;
    if (f.balance) f.balance->fall_times_s = fall_times_s, f.balance->fall_pushes = fall_pushes;
    return f;
  }
};

}  // namespace robian
