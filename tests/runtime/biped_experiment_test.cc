// resources/experiments/biped.json's claims on a seed it was not tuned on (nothing was tuned on
// the biped: the settings are improved.json's), with margins from the measured figures
// (docs/plant.md, "What the biped shows"). Seed 21 is one of the two of six that learn; the
// others are held at none or, on one, learn a rocking the guard cannot see, which this test does
// not hide: it checks what seed 21 does, and the balance figures every controller reports.
#include <gtest/gtest.h>

#include "tests/runtime/improved_experiment.h"

namespace robian {
namespace {

using testing_improved::improved;
using testing_improved::reductions;
using testing_improved::run;

TEST(BipedExperiment, SeedTwentyOneLearnsWithTheRockingIdentifiedAndNoneFalls) {
#ifdef ROBIAN_SANITIZED
  GTEST_SKIP() << "numbers, the Release tree checks them: deterministic, and ten times slower here";
#endif
  const ExperimentReport r = run(improved("biped.json"), 21);
  // The rocking found while it stood (measured 5.5 and 6 Hz, gains -0.77 and -0.73).
  ASSERT_TRUE(r.primary.identified.has_value());
  for (int a : {0, 2}) {
    EXPECT_GT(r.primary.identified->base_mode[a].frequency_hz, 4.0) << "axis " << a;
    EXPECT_LT(r.primary.identified->base_mode[a].gain, -0.3) << "axis " << a;
  }
  // Measured: X 39.2, Y 18.6, Z 43.1 %; the oracle 61.4 / 63.2 % on X / Z.
  const auto learned = reductions(r);
  EXPECT_GT(learned[0], 30.0);
  EXPECT_GT(learned[2], 33.0);
  EXPECT_GT(learned[1], 10.0);
  // The paper's pushes bring the uncontrolled robot to the edge of its feet, never over it.
  ASSERT_TRUE(r.none.balance.has_value());
  ASSERT_TRUE(r.primary.steering.balance.has_value());
  ASSERT_TRUE(r.oracle.balance.has_value());
  EXPECT_EQ(r.none.balance->falls, 0u);
  EXPECT_LT(r.none.balance->min_margin_m, 0.005);
  EXPECT_EQ(r.primary.steering.balance->falls, 0u);
  EXPECT_GT(r.primary.steering.balance->min_margin_m, 0.02);  // measured 53 mm: further from the edge
  EXPECT_EQ(r.oracle.balance->falls, 0u);
  ASSERT_TRUE(r.primary.learning_balance.has_value());
  EXPECT_EQ(r.primary.learning_balance->falls, 0u);
  // The reflex, designed on the bolted trunk, drives the robot onto its toes (measured: least
  // margin 0 mm, RMS force 7 times none's on X).
  EXPECT_GT(r.reflex.rms[0], 3.0 * r.none.rms[0]);
}

}  // namespace
}  // namespace robian
