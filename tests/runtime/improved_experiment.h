// The shipped improved experiments as the results tests run them: the file without its compared
// mode, one seed, and the steering stage's reductions against none.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "runtime/experiment.h"

namespace robian::testing_improved {

inline ExperimentConfig improved(const char* file) {
  ExperimentConfig c = load_experiment(std::string(ROBIAN_RESOURCES) + "/experiments/" + file);
  c.compare_mode.reset();  // the paper mode's side run is not what these tests look at
  return c;
}

inline ExperimentReport run(const ExperimentConfig& c, std::uint64_t seed) {
  ExperimentConfig seeded = c;
  seeded.reseed(seed);
  return run_experiment(seeded, {});
}

inline std::array<double, 3> reductions(const ExperimentReport& r) {
  std::array<double, 3> out{};
  for (int a = 0; a < 3; ++a) out[a] = reduction_pct(r.none.rms[a], r.primary.steering.rms[a]);
  return out;
}

}  // namespace robian::testing_improved
