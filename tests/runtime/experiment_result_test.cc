// The paper's experiment at full length (120 s of learning, 60 s steering runs), lockstep, over
// five seeds. Thresholds come from the measurements in docs/experiment.md, with a margin for
// the rounding differences between CPUs (-march=native):
//   from the compliant start, the sensitivity mode lowered X by 5.2-8.0 % and Z by 5.0-8.7 %
//   in every seed, 1.4-2.1 points more than the start itself steering untrained, and did
//   better than the paper's mode on both axes in every seed.
// From Table III's random start neither mode lowers the forces (not asserted: nothing to hold).
#include <gtest/gtest.h>

#include "engine/network_file.h"
#include "runtime/experiment.h"

namespace robian {
namespace {

TEST(PaperExperiment, TheSensitivityModeLowersXAndZFromTheCompliantStart) {
  ExperimentConfig config = load_experiment(ROBIAN_RESOURCES "/experiments/paper-small.json");
  ASSERT_TRUE(config.compare_mode.has_value());
  const NetworkDocument start = load_network(ROBIAN_RESOURCES "/networks/compliant-start.json");
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    config.reseed(seed);
    ExperimentOptions options;
    options.initial_network = start.parameters;
    const ExperimentReport report = run_experiment(config, options);
    ExperimentOptions untrained;
    untrained.steer_network = start.parameters;
    const ExperimentReport before = run_experiment(config, untrained);
    ASSERT_TRUE(report.compared.has_value());
    const ModeResult& paper = report.primary;
    const ModeResult& sensitivity = *report.compared;
    ASSERT_EQ(sensitivity.mode, ErrorMode::kSensitivity);
    for (int axis : {0, 2}) {
      const double with_sensitivity = reduction_pct(report.none.rms[axis], sensitivity.steering.rms[axis]);
      const double with_paper = reduction_pct(report.none.rms[axis], paper.steering.rms[axis]);
      std::printf(
          "seed %llu axis %c: sensitivity %.1f %%, paper %.1f %%, untrained %.1f %%, oracle %.1f %%\n",
          static_cast<unsigned long long>(seed), "xyz"[axis], with_sensitivity, with_paper,
          reduction_pct(before.none.rms[axis], before.primary.steering.rms[axis]),
          reduction_pct(report.none.rms[axis], report.oracle.rms[axis]));
      EXPECT_GT(with_sensitivity, 4.0) << "seed " << seed << " axis " << axis;
      EXPECT_GT(with_sensitivity, with_paper) << "seed " << seed << " axis " << axis;
      const double untrained_reduction =
          reduction_pct(before.none.rms[axis], before.primary.steering.rms[axis]);
      EXPECT_GT(with_sensitivity, untrained_reduction + 0.5) << "seed " << seed << " axis " << axis;
    }
    EXPECT_EQ(sensitivity.rejected, 0u);
    EXPECT_EQ(sensitivity.applied, sensitivity.iterations);
  }
}

}  // namespace
}  // namespace robian
