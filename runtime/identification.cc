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

void centre(std::vector<double>& v) {
  double mean = 0.0;
  for (double x : v) mean += x;
  mean /= static_cast<double>(std::max<std::size_t>(1, v.size()));
  for (double& x : v) x -= mean;
}

// The run's measured period-mean force along `axis`, for the `count` samples after the first, its
// mean removed.
std::vector<double> centred_force(const StepSample* run, int axis, std::size_t count) {
  std::vector<double> f(count);
  for (std::size_t i = 0; i < count; ++i) f[i] = run[i + 1].force[axis];
  centre(f);
  return f;
}

struct Fit {
  double mass = 1.0, base_gain = 0.0, sse = 0.0;
  BaseMode base;
};

// f ~ k p, k clamped to [0.25, 4].
Fit fit_mass(const std::vector<double>& f, const std::vector<double>& p) {
  double fp = 0.0, pp = 0.0;
  for (std::size_t i = 0; i < f.size(); ++i) fp += f[i] * p[i], pp += p[i] * p[i];
  Fit fit;
  fit.mass = pp > 1e-12 ? std::clamp(fp / pp, 0.25, 4.0) : 1.0;
  for (std::size_t i = 0; i < f.size(); ++i) fit.sse += (f[i] - fit.mass * p[i]) * (f[i] - fit.mass * p[i]);
  return fit;
}

// f ~ k p + g b by least squares (the 2 x 2 normal equations); an infinite sse where k leaves
// [0.25, 4] or the system is singular.
Fit fit_mass_and_base(const std::vector<double>& f, const std::vector<double>& p,
                      const std::vector<double>& b) {
  double pp = 0.0, pb = 0.0, bb = 0.0, fp = 0.0, fb = 0.0;
  for (std::size_t i = 0; i < f.size(); ++i)
    pp += p[i] * p[i], pb += p[i] * b[i], bb += b[i] * b[i], fp += f[i] * p[i], fb += f[i] * b[i];
  Fit fit;
  const double det = pp * bb - pb * pb;
  if (!(det > 1e-12 * pp * bb)) return Fit{1.0, 0.0, std::numeric_limits<double>::infinity(), {}};
  fit.mass = (fp * bb - fb * pb) / det;
  fit.base_gain = (pp * fb - pb * fp) / det;
  if (fit.mass < 0.25 || fit.mass > 4.0) return Fit{1.0, 0.0, std::numeric_limits<double>::infinity(), {}};
  for (std::size_t i = 0; i < f.size(); ++i) {
    const double e = f[i] - fit.mass * p[i] - fit.base_gain * b[i];
    fit.sse += e * e;
  }
  return fit;
}

// The period-mean force of a unit-gain base mode driven by one axis's loop (`t`) under the run's
// targets, for each sample after the first: the regressor of its gain.
void base_regressor(TorsoConfig t, int axis, const BaseMode& mode, int steps_per_propagation,
                    const StepSample* run, std::size_t length, std::vector<double>& out) {
  t.base_mode[axis] = mode;
  LinearAxisLoop loop(t, axis);
  const double origin = run[0].position[axis];
  out.clear();
  for (std::size_t i = 0; i < length; ++i) {
    double sum = 0.0;
    for (int k = 0; k < steps_per_propagation; ++k) {
      loop.step(run[i].target[axis] - origin);
      sum += loop.base_force();
    }
    if (i + 1 < length) out.push_back(sum / steps_per_propagation);
  }
}

// The grid's best base mode refined off the grid by a compass search over its frequency and
// damping (the gain by least squares at each point): the grid's quarter-hertz and coarse dampings
// leave a resonance that the closed loop's feedback through the push estimate is sensitive to.
Fit refine_base(const std::vector<double>& f, const std::vector<double>& p, const TorsoConfig& t, int axis,
                int steps_per_propagation, const StepSample* run, std::size_t length, Fit best) {
  std::vector<double> b;
  double step_hz = 0.5 * kBaseFrequencyStep_hz, step_zeta = 0.25 * best.base.damping;
  while (step_hz > 1e-3) {
    bool moved = false;
    for (const auto& [dh, dz] : {std::pair{1.0, 0.0}, {-1.0, 0.0}, {0.0, 1.0}, {0.0, -1.0}}) {
      const double hz = best.base.frequency_hz + dh * step_hz, zeta = best.base.damping + dz * step_zeta;
      if (hz < kBaseFrequencyLow_hz || hz > kBaseFrequencyHigh_hz || zeta < kBaseDampings.front() ||
          zeta > kBaseDampings.back())
        continue;
      base_regressor(t, axis, BaseMode{1.0, hz, zeta}, steps_per_propagation, run, length, b);
      centre(b);
      const Fit with = fit_mass_and_base(f, p, b);
      if (std::abs(with.base_gain) <= kBaseMaxGain && with.sse < best.sse)
        best = with, best.base = BaseMode{0.0, hz, zeta}, moved = true;
    }
    if (!moved) step_hz *= 0.5, step_zeta *= 0.5;
  }
  return best;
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
  // (the weight, a bias), by least squares per axis; jointly with a base mode where the force left
  // unexplained needs one (a robot rocking on its soles).
  std::vector<double> predicted, file, base;
  double sse = 0.0, file_sse = 0.0;
  for (int a = 0; a < 3; ++a) {
    const TorsoConfig identified = scaled(model, out.steps, a, out.bandwidth_scale[a]);
    replay_axis(identified, a, steps_per_propagation, run, length, &predicted);
    replay_axis(scaled(model, out.steps, a, 1.0), a, steps_per_propagation, run, length, &file);
    const std::vector<double> f = centred_force(run, a, predicted.size());
    centre(predicted);
    centre(file);
    Fit fit = fit_mass(f, predicted);
    if (std::sqrt(fit.sse / static_cast<double>(f.size())) > kBaseMinResidual_N) {
      Fit best = fit;
      for (double hz = kBaseFrequencyLow_hz; hz <= kBaseFrequencyHigh_hz + 1e-9; hz += kBaseFrequencyStep_hz)
        for (double zeta : kBaseDampings) {
          base_regressor(identified, a, BaseMode{1.0, hz, zeta}, steps_per_propagation, run, length, base);
          centre(base);
          const Fit with = fit_mass_and_base(f, predicted, base);
          if (std::abs(with.base_gain) <= kBaseMaxGain && with.sse < best.sse)
            best = with, best.base = BaseMode{0.0, hz, zeta};
        }
      // The model's base is driven by its own mass's force, k times the file's: its gain divides by k.
      if (best.sse <= (1.0 - kBaseMinGain) * fit.sse) {
        fit = refine_base(f, predicted, identified, a, steps_per_propagation, run, length, best);
        out.base_mode[a] = BaseMode{fit.base_gain / fit.mass, fit.base.frequency_hz, fit.base.damping};
      }
    }
    out.mass_scale[a] = fit.mass;
    sse += fit.sse;
    for (std::size_t i = 0; i < f.size(); ++i) file_sse += (f[i] - file[i]) * (f[i] - file[i]);
  }
  out.force_fit_rms_N = std::sqrt(sse / n);
  out.file_force_rms_N = std::sqrt(file_sse / n);
  return out;
}

}  // namespace robian
