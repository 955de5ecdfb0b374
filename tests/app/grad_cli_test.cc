// `robian grad` end to end: the real binary, real files, its JSON parsed back.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/network_file.h"
#include "engine/trajectory.h"
#include "tests/app/cli_harness.h"
#include "tests/engine/test_networks.h"

namespace robian {
namespace {

namespace fs = std::filesystem;

using testing::slurp;

class GradCli : public testing::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    spec_ = testing::make_spec(6, 5, 3, Activation::kTanh, 0.01);
    doc_.spec = spec_;
    doc_.parameters = initial_parameters(spec_, InitRanges{}, 77);
    doc_.state = 0.1 * Eigen::VectorXd::Ones(spec_.size());
    save_network(dir_ / "net.json", doc_);
    traj_ = testing::smooth_trajectory(spec_, 30, 3);
    std::ofstream csv(dir_ / "traj.csv");
    csv.precision(17);
    csv << "in_0,in_1,in_2,in_3,in_4,in_5,e_0,e_1,e_2\n";
    for (int r = 0; r < traj_.steps(); ++r) {
      for (int c = 0; c < 6; ++c) csv << traj_.inputs(r, c) << ",";
      csv << traj_.errors(r, 0) << "," << traj_.errors(r, 1) << "," << traj_.errors(r, 2) << "\n";
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  NetworkSpec spec_;
  NetworkDocument doc_;
  Trajectory traj_;
};

TEST_F(GradCli, PrintsLossAndGradientOfOneLearningIteration) {
  const Result r =
      run("grad --network " + path("net.json") + " --trajectory " + path("traj.csv") + " --window 10");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const WindowGradient expected = window_gradient(spec_, doc_.parameters, *doc_.state, traj_, 10);
  EXPECT_NEAR(j["loss"].get<double>(), expected.loss, 1e-15);
  const int n = spec_.size();
  ASSERT_EQ(j["grad"]["weights"].size(), static_cast<std::size_t>(n));
  ASSERT_EQ(j["grad"]["bias"].size(), static_cast<std::size_t>(n));
  ASSERT_EQ(j["grad"]["tau"].size(), static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    ASSERT_EQ(j["grad"]["weights"][i].size(), static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k)
      EXPECT_NEAR(j["grad"]["weights"][i][k].get<double>(), expected.gradient.weights()(i, k), 1e-15);
    EXPECT_NEAR(j["grad"]["bias"][i].get<double>(), expected.gradient.bias()[i], 1e-15);
    EXPECT_NEAR(j["grad"]["tau"][i].get<double>(), expected.gradient.tau()[i], 1e-15);
  }
  // Inputs have no incoming weights, bias or tau: zeros.
  EXPECT_EQ(j["grad"]["weights"][3][2], 0.0);
  EXPECT_EQ(j["grad"]["tau"][0], 0.0);
  EXPECT_NE(j["grad"]["weights"][3][8], 0.0);
}

TEST_F(GradCli, StateDefaultsToZero) {
  doc_.state.reset();
  save_network(dir_ / "nostate.json", doc_);
  const Result r =
      run("grad --network " + path("nostate.json") + " --trajectory " + path("traj.csv") + " --window 4");
  ASSERT_EQ(r.status, 0) << r.err;
  const WindowGradient expected =
      window_gradient(spec_, doc_.parameters, Eigen::VectorXd::Zero(spec_.size()), traj_, 4);
  EXPECT_NEAR(nlohmann::json::parse(r.out)["loss"].get<double>(), expected.loss, 1e-15);
}

TEST_F(GradCli, BadArgumentsAndFilesFailClearly) {
  struct Case {
    std::string args, message;
  };
  std::ofstream(dir_ / "broken.json") << "{\"format\": \"robian-ctrnn\", \"version\": 1, \"dt\": ";
  std::ofstream(dir_ / "short.csv") << "in_0,in_1\n1,2\n";
  const std::string net = " --network " + path("net.json");
  const std::string traj = " --trajectory " + path("traj.csv");
  const std::vector<Case> cases = {
      {"grad" + net + traj, "--window"},
      {"grad" + net + traj + " --window 0", "--window"},
      {"grad" + net + traj + " --window abc", "--window"},
      {"grad" + net + traj + " --window 31", "exceeds the 30 rows"},
      {"grad --network " + path("absent.json") + traj + " --window 3", "absent.json"},
      {"grad --network " + path("broken.json") + traj + " --window 3", "broken.json: not valid JSON"},
      {"grad" + net + " --trajectory " + path("short.csv") + " --window 1",
       "short.csv: header lacks column in_2"},
      {"", "subcommand"},
      {"frobnicate", "frobnicate"},
  };
  for (const Case& c : cases) {
    const Result r = run(c.args);
    EXPECT_NE(r.status, 0) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\nstderr: " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args;
  }
}

TEST_F(GradCli, InitWritesALoadableTableThreeNetwork) {
  const Result r = run("init --out " + path("fresh.json") + " --seed 9 --hidden 4 --activation logistic");
  ASSERT_EQ(r.status, 0) << r.err;
  const NetworkDocument doc = load_network(dir_ / "fresh.json");
  EXPECT_EQ(doc.spec.topology, (Topology{6, 4, 3}));
  EXPECT_EQ(doc.spec.activation, Activation::kLogistic);
  NetworkSpec spec = doc.spec;
  EXPECT_EQ(doc.parameters, initial_parameters(spec, InitRanges{}, 9));  // same seed, same network
  EXPECT_EQ(doc.metadata.at("seed"), "9");

  // An existing file is kept unless --force.
  const Result again = run("init --out " + path("fresh.json") + " --seed 10");
  EXPECT_NE(again.status, 0);
  EXPECT_NE(again.err.find("--force"), std::string::npos) << again.err;
  EXPECT_EQ(load_network(dir_ / "fresh.json").parameters, doc.parameters);
  EXPECT_EQ(run("init --out " + path("fresh.json") + " --seed 10 --force").status, 0);
  EXPECT_FALSE(load_network(dir_ / "fresh.json").parameters == doc.parameters);
}

TEST_F(GradCli, InitRejectsBadValues) {
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"--tau-max 0.001", "tau_max"}, {"--activation relu", "relu"},
      {"--outputs 0", "outputs"},     {"--dt -1", "dt"},
      {"--weight-min 6", "weight"},   {"--hidden x", "--hidden"},
  };
  for (const Case& c : cases) {
    const Result r = run("init --out " + path("bad.json") + " " + c.args);
    EXPECT_NE(r.status, 0) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\nstderr: " << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "bad.json")) << c.args;
  }
}

}  // namespace
}  // namespace robian
