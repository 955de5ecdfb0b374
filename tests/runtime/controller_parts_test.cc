// The fallback guard as a part (runtime/controller_parts.h): windows judged against no control's
// cost, the best set kept, a revert, and a revert that does not help holding at neutral.
#include "runtime/controller_parts.h"

#include <gtest/gtest.h>

#include <string>

#include "runtime/experiment.h"

namespace robian {
namespace {

struct GuardRig {
  ExperimentConfig experiment = load_experiment(std::string(ROBIAN_RESOURCES) + "/experiments/improved.json");
  ControllerConfig config = controller_config(experiment, ErrorMode::kClosedLoop);
  Parameters initial = initial_parameters(config.spec, experiment.init, 1);
  FallbackGuard guard{config, initial};
  int window = static_cast<int>(std::lround(config.guard_window_s / config.spec.dt));

  // One window of steps whose cost is `ratio` times no control's (1 N of estimated pushes per
  // axis, above the judging floor), learnt with `current`.
  FallbackGuard::Judged window_at(double ratio, const Parameters& current) {
    const double none = 1.0 / (config.force_scale_N * config.force_scale_N);
    FallbackGuard::Judged last;
    for (int k = 0; k < window; ++k) {
      const FallbackGuard::Judged j = guard.add(
          {ratio * none, ratio * none, ratio * none, none, none, none, none, none, none}, current, false);
      if (j.judged) last = j;
    }
    return last;
  }
};

TEST(FallbackGuard, KeepsTheBestSetAndRevertsToIt) {
  GuardRig rig;
  ASSERT_GT(rig.config.guard_window_s, 0.0);
  Parameters good = rig.initial, bad = rig.initial;
  good.flat()[0] += 1.0;
  bad.flat()[0] += 2.0;
  const FallbackGuard::Judged first = rig.window_at(0.6, good);
  EXPECT_TRUE(first.judged);
  EXPECT_TRUE(first.new_best);
  EXPECT_NEAR(first.ratio, 0.6, 1e-9);
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kNone);
  rig.window_at(2.0, bad);  // above revert_above (1.5)
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kRevert);
  EXPECT_EQ(rig.guard.best().flat(), good.flat());
  // The best set within the limit again: the next bad window reverts again.
  rig.window_at(0.9, good);
  rig.window_at(2.0, bad);
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kRevert);
}

// A robot rocking on its soles can keep a limit cycle going whatever the set: a revert that the
// next judged window finds still above the limit holds at neutral.
TEST(FallbackGuard, ARevertThatDoesNotHelpHoldsAtNeutral) {
  GuardRig rig;
  rig.window_at(0.6, rig.initial);
  rig.window_at(3.0, rig.initial);
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kRevert);
  rig.window_at(3.0, rig.guard.best());  // the best set, put back, no better
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kHold);
  // A new set (a reset, a load) starts over.
  rig.guard.restart(rig.initial);
  rig.window_at(0.6, rig.initial);
  rig.window_at(3.0, rig.initial);
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kRevert);
}

}  // namespace
}  // namespace robian
