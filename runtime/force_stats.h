// Force statistics from the 1 kHz sensor: RMS and peak per axis (F_Y less the weight), with a
// learning curve in windows of fixed length. Shared by the experiment and its references.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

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

  void add(const Measurement& m) {
    for (int a = 0; a < 3; ++a) {
      const double f = m.wrench.force[a] - (a == 1 ? weight : 0.0);
      sum_sq[a] += f * f;
      peak[a] = std::max(peak[a], std::abs(f));
      window_sq[a] += f * f;
    }
    ++count;
    ++window_count;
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
    return f;
  }
};

}  // namespace robian
