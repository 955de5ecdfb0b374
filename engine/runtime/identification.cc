#include "engine/runtime/identification.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "engine/base/format.h"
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

IdentifiedDelay identify_command_delay(const TorsoConfig& model, int steps_per_propagation,
                                       const std::vector<StepSample>& samples, int max_steps) {
  // The longest run of consecutive propagation steps (a lost link leaves gaps).
  std::size_t best_begin = 0, best_length = 0;
  for (std::size_t begin = 0; begin < samples.size();) {
    std::size_t end = begin + 1;
    while (end < samples.size() && samples[end].step == samples[end - 1].step + 1) ++end;
    if (end - begin > best_length) best_begin = begin, best_length = end - begin;
    begin = end;
  }
  if (best_length < 20)
    throw std::invalid_argument(
        cat("identification: ", best_length, " consecutive propagation steps, at least 20 are needed"));
  IdentifiedDelay out;
  out.samples = best_length;
  double best = std::numeric_limits<double>::infinity();
  for (int d = 0; d <= max_steps; ++d) {
    TorsoConfig t = model;
    t.command_delay_s = d * t.step_s;
    std::array<LinearAxisLoop, 3> loop{LinearAxisLoop(t, 0), LinearAxisLoop(t, 1), LinearAxisLoop(t, 2)};
    // The model starts at rest where the plant was: positions and targets relative to its first position.
    const StepSample& first = samples[best_begin];
    double sse = 0.0;
    for (std::size_t i = best_begin; i < best_begin + best_length; ++i) {
      const StepSample& s = samples[i];
      if (i > best_begin)
        for (int a = 0; a < 3; ++a) {
          const double e = (s.position[a] - first.position[a]) - loop[a].position();
          sse += e * e;
        }
      // The target P sent at this step, for the physics steps until the next.
      for (int k = 0; k < steps_per_propagation; ++k)
        for (int a = 0; a < 3; ++a) loop[a].step(s.target[a] - first.position[a]);
    }
    const double rms = std::sqrt(sse / (3.0 * static_cast<double>(best_length - 1)));
    if (d == 0) out.zero_delay_rms_m = rms;
    if (rms < best - 1e-12) best = rms, out.steps = d;
  }
  out.delay_s = out.steps * model.step_s;
  out.fit_rms_m = best;
  return out;
}

}  // namespace robian
