#include "engine/error_signal.h"

#include <gtest/gtest.h>

#include <cmath>

namespace robian {
namespace {

TEST(ForceErrorSignal, IsTheDrivenAxisForceWithGainAndOffset) {
  ForceErrorSignal s;
  s.channels = {{Axis::kX, 0.5}, {Axis::kY, 1.0}, {Axis::kZ, -2.0}};
  s.offset = {0.0, 13.0 * 9.81, 0.0};  // F_Y minus the torso's weight
  ASSERT_NO_THROW(s.validate(3));
  Wrench w;
  w.force = {4.0, 13.0 * 9.81 + 1.5, -3.0};
  w.moment = {100.0, 100.0, 100.0};  // moments do not enter eq. 4
  Eigen::VectorXd e(3);
  s.compute(w, e);
  EXPECT_DOUBLE_EQ(e[0], 2.0);
  EXPECT_NEAR(e[1], 1.5, 1e-12);
  EXPECT_DOUBLE_EQ(e[2], 6.0);
}

TEST(ForceErrorSignal, AnOutputMayDriveAnyAxis) {
  ForceErrorSignal s;
  s.channels = {{Axis::kZ, 1.0}, {Axis::kX, 1.0}};
  Wrench w;
  w.force = {1.0, 2.0, 3.0};
  Eigen::VectorXd e(2);
  s.compute(w, e);
  EXPECT_EQ(e[0], 3.0);
  EXPECT_EQ(e[1], 1.0);
}

TEST(ForceErrorSignal, ValidationNamesTheProblem) {
  ForceErrorSignal s;
  EXPECT_THROW(s.validate(2), std::invalid_argument);  // 3 channels, 2 outputs
  s.channels[1].gain = std::nan("");
  try {
    s.validate(3);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("channel 1"), std::string::npos) << e.what();
  }
  s = ForceErrorSignal{};
  s.offset[1] = INFINITY;
  EXPECT_THROW(s.validate(3), std::invalid_argument);
}

TEST(Axis, ParsesAndRejects) {
  EXPECT_EQ(parse_axis("x"), Axis::kX);
  EXPECT_EQ(parse_axis("Z"), Axis::kZ);
  EXPECT_THROW(parse_axis("w"), std::invalid_argument);
  EXPECT_EQ(to_string(Axis::kY), "y");
}

TEST(TrackingErrorSignal, IsOutputMinusTarget) {
  Eigen::VectorXd y(2), target(2), e(2);
  y << 0.5, -0.25;
  target << 0.25, 0.25;
  TrackingErrorSignal::compute(y, target, e);
  EXPECT_EQ(e[0], 0.25);
  EXPECT_EQ(e[1], -0.5);
}

}  // namespace
}  // namespace robian
