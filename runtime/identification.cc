#include "runtime/identification.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>
#include <utility>

#include "base/format.h"
#include "plant/linear_loop.h"

namespace robian {

std::array<double, 3> excitation(std::uint64_t step, double amplitude) {
  std::array<double, 3> e{};
  const std::uint64_t slot = step / 10;
  for (int a = 0; a < 3; ++a) {
    // A hash of (slot, axis): one bit of it is the sign, so the axes are uncorrelated.
    std::uint64_t h =
        (slot + 1) * 0x9E3779B97F4A7C15ull ^ (static_cast<std::uint64_t>(a) + 1) * 0xC2B2AE3D27D4EB4Full;
    h ^= h >> 31, h *= 0xBF58476D1CE4E5B9ull, h ^= h >> 29;
    e[a] = (h & 1) ? amplitude : -amplitude;
  }
  return e;
}

namespace {

// The longest run of consecutive propagation steps (a lost link leaves gaps): [begin, begin + length).
std::pair<std::size_t, std::size_t> longest_run(const std::vector<StepSample>& samples) {
  std::size_t best_begin = 0, best_length = 0;
  for (std::size_t begin = 0; begin < samples.size();) {
    std::size_t end = begin + 1;
    while (end < samples.size() && samples[end].step == samples[end - 1].step + 1) ++end;
    if (end - begin > best_length) best_begin = begin, best_length = end - begin;
    begin = end;
  }
  return {best_begin, best_length};
}

// One axis's loop (`t`) driven by the run's targets from rest where the plant was: the sum of
// squared encoder errors, and into `force` (if given) the period-mean force it predicts for each
// sample after the first.
double replay_axis(const TorsoConfig& t, int axis, int steps_per_propagation, const StepSample* run,
                   std::size_t length, std::vector<double>* force) {
  LinearAxisLoop loop(t, axis);
  const double origin = run[0].position[axis];
  double sse = 0.0;
  if (force) force->clear();
  for (std::size_t i = 0; i < length; ++i) {
    if (i > 0) {
      const double e = (run[i].position[axis] - origin) - loop.position();
      sse += e * e;
    }
    // The target P sent at this step, for the physics steps until the next; the next sample's
    // force is the mean over them.
    double sum = 0.0;
    for (int k = 0; k < steps_per_propagation; ++k) sum += loop.step(run[i].target[axis] - origin);
    if (force && i + 1 < length) force->push_back(sum / steps_per_propagation);
  }
  return sse;
}

TorsoConfig scaled(const TorsoConfig& model, int delay_steps, int axis, double bandwidth) {
  TorsoConfig t = model;
  t.command_delay_s = delay_steps * t.step_s;
  t.actuator[axis].bandwidth_hz *= bandwidth;
  return t;
}

}  // namespace

IdentifiedDelay identify_command_delay(const TorsoConfig& model, int steps_per_propagation,
                                       const std::vector<StepSample>& samples, int max_steps, bool loop) {
  const auto [begin, length] = longest_run(samples);
  if (length < 20)
    throw std::invalid_argument(
        cat("identification: ", length, " consecutive propagation steps, at least 20 are needed"));
  const StepSample* run = samples.data() + begin;
  IdentifiedDelay out;
  out.samples = length;
  out.loop = loop;
  const double n = 3.0 * static_cast<double>(length - 1);
  double best = std::numeric_limits<double>::infinity();
  for (int d = 0; d <= max_steps; ++d) {
    // Each axis at its best bandwidth for this delay (only the file's without `loop`).
    double sse = 0.0;
    std::array<double, 3> bandwidth{1.0, 1.0, 1.0};
    for (int a = 0; a < 3; ++a) {
      double axis_best = std::numeric_limits<double>::infinity();
      for (double b :
           loop ? std::span<const double>(kBandwidthScales) : std::span<const double>(&bandwidth[a], 1)) {
        const double e = replay_axis(scaled(model, d, a, b), a, steps_per_propagation, run, length, nullptr);
        if (e < axis_best - 1e-15) axis_best = e, bandwidth[a] = b;
      }
      sse += axis_best;
    }
    const double rms = std::sqrt(sse / n);
    if (d == 0 && !loop) out.zero_delay_rms_m = rms;
    if (rms < best - 1e-12) best = rms, out.steps = d, out.bandwidth_scale = bandwidth;
  }
  if (loop) {  // the file's loop without delay, for comparison
    double sse = 0.0;
    for (int a = 0; a < 3; ++a)
      sse += replay_axis(scaled(model, 0, a, 1.0), a, steps_per_propagation, run, length, nullptr);
    out.zero_delay_rms_m = std::sqrt(sse / n);
  }
  out.delay_s = out.steps * model.step_s;
  out.fit_rms_m = best;
  if (!loop) return out;

  // The mass: the measured period-mean force against the identified loop's, their means removed
  // (the weight, a bias), by least squares per axis.
  std::vector<double> predicted, file;
  double sse = 0.0, file_sse = 0.0;
  for (int a = 0; a < 3; ++a) {
    replay_axis(scaled(model, out.steps, a, out.bandwidth_scale[a]), a, steps_per_propagation, run, length,
                &predicted);
    replay_axis(scaled(model, out.steps, a, 1.0), a, steps_per_propagation, run, length, &file);
    const std::size_t m = predicted.size();
    double mean_f = 0.0, mean_p = 0.0, mean_q = 0.0;
    for (std::size_t i = 0; i < m; ++i)
      mean_f += run[i + 1].force[a], mean_p += predicted[i], mean_q += file[i];
    const double count = static_cast<double>(m);
    mean_f /= count, mean_p /= count, mean_q /= count;
    double fp = 0.0, pp = 0.0;
    for (std::size_t i = 0; i < m; ++i) {
      fp += (run[i + 1].force[a] - mean_f) * (predicted[i] - mean_p);
      pp += (predicted[i] - mean_p) * (predicted[i] - mean_p);
    }
    const double k = pp > 1e-12 ? std::clamp(fp / pp, 0.25, 4.0) : 1.0;
    out.mass_scale[a] = k;
    for (std::size_t i = 0; i < m; ++i) {
      const double f = run[i + 1].force[a] - mean_f;
      sse += (f - k * (predicted[i] - mean_p)) * (f - k * (predicted[i] - mean_p));
      file_sse += (f - (file[i] - mean_q)) * (f - (file[i] - mean_q));
    }
  }
  out.force_fit_rms_N = std::sqrt(sse / n);
  out.file_force_rms_N = std::sqrt(file_sse / n);
  return out;
}

}  // namespace robian
