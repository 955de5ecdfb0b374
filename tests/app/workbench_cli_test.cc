// robian-workbench's command line, run as a user would (Qt's offscreen platform): bad options
// are refused with exit 2 before any window, a screenshot that cannot be written exits 1.
#include <gtest/gtest.h>

#include "tests/app/cli_harness.h"

namespace robian {
namespace {

class WorkbenchCli : public testing::CliTest {};

TEST_F(WorkbenchCli, BadOptionsAreRefusedWithExitTwo) {
  for (const char* bad :
       {"--screenshot s.png --after inf", "--screenshot s.png --after 3000000",
        "--screenshot s.png --after nan", "--screenshot s.png --after -1",
        "--screenshot s.png --after 1 --push-at nan", "--push-at 1", "--tab 9", "--tab x"}) {
    const Result r = run(bad);
    EXPECT_EQ(r.status, 2) << bad << ": " << r.err;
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

TEST_F(WorkbenchCli, ABadExperimentFileExitsOneNamingIt) {
  const Result r = run("--config /dev/zero");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("/dev/zero: not a regular file"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace robian
