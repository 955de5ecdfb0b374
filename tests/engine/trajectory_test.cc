#include "engine/trajectory.h"

#include <gtest/gtest.h>

#include "engine/network_file.h"
#include "tests/engine/test_networks.h"

namespace robian {
namespace {

std::string csv_error(const std::string& text, int inputs = 2, int outputs = 1) {
  try {
    parse_trajectory_csv(text, "traj.csv", inputs, outputs);
  } catch (const FileError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("traj.csv: ", 0), 0u) << what;
    return what;
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return {};
}

TEST(TrajectoryCsv, ReadsColumnsByName) {
  const Trajectory t = parse_trajectory_csv("e_0, in_1,in_0\r\n0.5,2,1\n-0.5,4,3\n\n", "traj.csv", 2, 1);
  ASSERT_EQ(t.steps(), 2);
  EXPECT_EQ(t.inputs(0, 0), 1.0);
  EXPECT_EQ(t.inputs(0, 1), 2.0);
  EXPECT_EQ(t.errors(0, 0), 0.5);
  EXPECT_EQ(t.inputs(1, 0), 3.0);
  EXPECT_EQ(t.errors(1, 0), -0.5);
}

TEST(TrajectoryCsv, BadFilesAreNamedPrecisely) {
  EXPECT_NE(csv_error("").find("empty"), std::string::npos);
  EXPECT_NE(csv_error("in_0,in_1,e_0\n").find("no data rows"), std::string::npos);
  EXPECT_NE(csv_error("in_0,e_0\n1,2\n").find("lacks column in_1"), std::string::npos);
  EXPECT_NE(csv_error("in_0,in_1,e_0,e_1\n1,2,3,4\n").find("\"e_1\""), std::string::npos);
  EXPECT_NE(csv_error("in_0,in_1,x\n").find("\"x\""), std::string::npos);
  EXPECT_NE(csv_error("in_0,in_0,e_0\n").find("twice"), std::string::npos);
  EXPECT_NE(csv_error("in_0,in_1,e_0\n1,2\n").find("line 2 has 2 fields"), std::string::npos);
  EXPECT_NE(csv_error("in_0,in_1,e_0\n1,2,3\n1,abc,3\n").find("line 3, column \"in_1\""), std::string::npos);
  EXPECT_NE(csv_error("in_0,in_1,e_0\n1,nan,3\n").find("not finite"), std::string::npos);
  EXPECT_NE(csv_error("in_0,in_1,e_0\n1,,3\n").find("is not a number"), std::string::npos);
  // Names are exact: a leading zero or sign would alias another column.
  EXPECT_NE(csv_error("in_0,in_01,e_0\n1,2,3\n").find("\"in_01\" is not one of"), std::string::npos);
  EXPECT_NE(csv_error("in_00,in_1,e_0\n1,2,3\n").find("\"in_00\""), std::string::npos);
  EXPECT_NE(csv_error("in_0,in_1,e_+0\n1,2,3\n").find("\"e_+0\""), std::string::npos);
  EXPECT_NE(csv_error("in_0,in_1,e_\n1,2,3\n").find("\"e_\""), std::string::npos);
}

TEST(WindowGradient, RejectsBadWindowAndShapes) {
  const NetworkSpec spec = testing::make_spec(2, 2, 1);
  const Parameters p = testing::moderate_parameters(spec, 1);
  const Trajectory t = testing::smooth_trajectory(spec, 5, 1);
  const Eigen::VectorXd y0 = Eigen::VectorXd::Zero(spec.size());
  EXPECT_THROW(window_gradient(spec, p, y0, t, 0), std::invalid_argument);
  EXPECT_THROW(window_gradient(spec, p, y0, t, 6), std::invalid_argument);
  EXPECT_THROW(window_gradient(spec, p, Eigen::VectorXd::Zero(3), t, 2), std::invalid_argument);
  EXPECT_NO_THROW(window_gradient(spec, p, y0, t, 5));
}

}  // namespace
}  // namespace robian
