// robian-workbench's command line, run as a user would (Qt's offscreen platform), with the exit
// statuses of docs/cli.md: a usage problem exits 2 and a bad value 1, both naming the option,
// before any window; a screenshot that cannot be written exits 1.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/app/cli_harness.h"

namespace robian {
namespace {

class WorkbenchCli : public testing::CliTest {};

TEST_F(WorkbenchCli, UsageProblemsExitTwo) {
  for (const char* bad :
       {"--bogus", "--screenshot", "--tab", "--push-at 1", "--after 1", "--after inf --config /dev/zero",
        "--lockstep --realtime", "--experiment-report r.json --screenshot s.png",
        "--experiment-report r.json --start"}) {
    const Result r = run(bad);
    EXPECT_EQ(r.status, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("robian-workbench: "), std::string::npos) << bad << ": " << r.err;
  }
  EXPECT_NE(run("--bogus").err.find("bogus"), std::string::npos);
  EXPECT_NE(run("--after 1").err.find("--after goes with --screenshot"), std::string::npos);
  const Result help = run("--help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("--screenshot"), std::string::npos) << help.out;
  EXPECT_EQ(run("--version").status, 0);
}

// The workbench runs robian run's experiment: the same file and seed in lockstep give the same
// report, every figure bit for bit (all but the wall-clock timing and speed).
TEST_F(WorkbenchCli, TheExperimentReportIsRobianRunsBitForBit) {
  const std::string config = std::string(ROBIAN_TESTS) + "/app/short-experiment.json";
  const Result gui =
      run("--config " + config + " --seed 5 --lockstep --experiment-report " + path("gui.json"));
  ASSERT_EQ(gui.status, 0) << gui.err;
  const std::string cmd = std::string(ROBIAN_ROBIAN) + " run --config " + config +
                          " --seed 5 --quiet --no-trace --out " + path("cli") + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const auto gui_report = nlohmann::json::parse(testing::slurp(dir_ / "gui.json"));
  EXPECT_EQ(gui_report["created_by"].get<std::string>().rfind("robian-workbench 0.1.0 (commit ", 0), 0u)
      << gui_report["created_by"];
  EXPECT_EQ(gui_report["experiment"]["seed"], 5);  // what ran: the file's, with the seed chosen
  // All but the wall clock's figures and who made it when.
  auto figures = [](nlohmann::json j) {
    for (const char* wall : {"timing", "speed", "propagation_start_lateness_us", "created_by", "created_at"})
      j.erase(wall);
    return j;
  };
  const auto a = figures(gui_report);
  const auto b = figures(nlohmann::json::parse(testing::slurp(dir_ / "cli" / "report.json")));
  EXPECT_EQ(a["seed"], 5);
  EXPECT_TRUE(a["baseline"].is_object());
  EXPECT_EQ(a, b) << nlohmann::json::diff(a, b).dump(1);
  // A report that cannot be written: exit 1, naming the file.
  const Result unwritable = run("--config " + config + " --experiment-report /nonexistent-dir/r.json");
  EXPECT_EQ(unwritable.status, 1);
  EXPECT_NE(unwritable.err.find("/nonexistent-dir/r.json"), std::string::npos) << unwritable.err;
}

TEST_F(WorkbenchCli, BadValuesExitOneNamingTheOption) {
  for (const char* bad : {"--screenshot s.png --after inf", "--screenshot s.png --after 3000000",
                          "--screenshot s.png --after nan", "--screenshot s.png --after -1",
                          "--screenshot s.png --after 1 --push-at nan", "--tab 9", "--tab x", "--seed x",
                          "--seed -3", "--board nonsense", "--open-run /nonexistent-dir"}) {
    const Result r = run(bad);
    EXPECT_EQ(r.status, 1) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("robian-workbench: --"), std::string::npos) << bad << ": " << r.err;
  }
}

TEST_F(WorkbenchCli, AScreenshotThatCannotBeWrittenExitsOne) {
  const Result bad = run("--screenshot /nonexistent-dir/s.png --after 0.2");
  EXPECT_EQ(bad.status, 1) << bad.err;
  EXPECT_NE(bad.err.find("cannot write /nonexistent-dir/s.png"), std::string::npos) << bad.err;
  const Result good = run("--screenshot " + path("s.png") + " --after 0.2");
  EXPECT_EQ(good.status, 0) << good.err;
  EXPECT_TRUE(std::filesystem::file_size(path("s.png")) > 1000);
}

// Without a display (a terminal over ssh, a script): the help, the version and every usage
// problem answer as with one; a run says there is no display, instead of Qt's abort.
TEST_F(WorkbenchCli, WithoutADisplayItAnswersAndNeverAborts) {
  auto bare = [&](const std::string& args) {
    const std::string cmd =
        "env -u DISPLAY -u WAYLAND_DISPLAY -u QT_QPA_PLATFORM XDG_CONFIG_HOME=" + (dir_ / "config").string() +
        " " + std::string(ROBIAN_WORKBENCH) + " " + args + " >" + (dir_ / "out").string() + " 2>" +
        (dir_ / "err").string();
    const int raw = std::system(cmd.c_str());
    return Result{WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, testing::slurp(dir_ / "out"),
                  testing::slurp(dir_ / "err")};
  };
  const Result help = bare("--help");
  EXPECT_EQ(help.status, 0) << help.err;
  EXPECT_NE(help.out.find("--screenshot"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("Usage: robian-workbench [options]"), std::string::npos) << help.out;
  const Result version = bare("--version");
  EXPECT_EQ(version.status, 0) << version.err;
  EXPECT_NE(version.out.find("robian-workbench "), std::string::npos) << version.out;
  EXPECT_EQ(bare("--bogus").status, 2);
  EXPECT_EQ(bare("--tab 9").status, 1);
  const Result run = bare("");
  EXPECT_EQ(run.status, 1) << run.err;
  EXPECT_NE(run.err.find("robian-workbench: no display"), std::string::npos) << run.err;
}

TEST_F(WorkbenchCli, ABadExperimentFileExitsOneNamingIt) {
  const Result r = run("--config /dev/zero");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("/dev/zero: not a regular file"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace robian
