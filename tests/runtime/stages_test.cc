// The experiment's stages: one plan for robian run and the workbench's session.
#include "runtime/stages.h"

#include <gtest/gtest.h>

namespace robian {
namespace {

TEST(StagePlan, SaysTheStageOfATimeAndWhatItDoes) {
  const StagePlan plan(4.5, 120.0, 60.0);
  EXPECT_EQ(plan.at(0.0), Stage::kStand);
  EXPECT_EQ(plan.at(4.4999), Stage::kStand);
  EXPECT_EQ(plan.at(4.5), Stage::kLearn);
  EXPECT_EQ(plan.at(124.4999), Stage::kLearn);
  EXPECT_EQ(plan.at(124.5), Stage::kSteer);
  EXPECT_EQ(plan.at(1e6), Stage::kSteer);  // a live session steers for as long as it runs
  EXPECT_DOUBLE_EQ(plan.start(Stage::kLearn), 4.5);
  EXPECT_DOUBLE_EQ(plan.start(Stage::kSteer), 124.5);
  EXPECT_DOUBLE_EQ(plan.length(Stage::kSteer), 60.0);
  EXPECT_DOUBLE_EQ(plan.length(Stage::kFree), 0.0);
  EXPECT_TRUE(StagePlan::learning(Stage::kLearn));
  EXPECT_FALSE(StagePlan::learning(Stage::kStand));
  EXPECT_FALSE(StagePlan::learning(Stage::kSteer));
  EXPECT_EQ(StagePlan::name(Stage::kStand), "stand");
  EXPECT_EQ(StagePlan::name(Stage::kSteer), "steer");
  // The trace's stage column.
  EXPECT_EQ(static_cast<int>(Stage::kStand), 0);
  EXPECT_EQ(static_cast<int>(Stage::kLearn), 1);
  EXPECT_EQ(static_cast<int>(Stage::kSteer), 2);
  // No stand stage: learning from the start.
  EXPECT_EQ(StagePlan(0.0, 10.0, 5.0).at(0.0), Stage::kLearn);
}

}  // namespace
}  // namespace robian
