// robian-board's command line: the exit statuses of docs/cli.md, and files checked before it
// serves.
#include <gtest/gtest.h>

#include "tests/app/cli_harness.h"

namespace robian {
namespace {

class BoardCli : public testing::CliTest {};

TEST_F(BoardCli, UsageErrorsExitTwoBadValuesAndFilesOne) {
  EXPECT_EQ(run("").status, 2);  // --port is required
  EXPECT_EQ(run("--port 9000 --bogus").status, 2);
  for (const char* bad : {"--port -1", "--port 65536", "--port x", "--port 9000 --hold fast"}) {
    const Result r = run(bad);
    EXPECT_EQ(r.status, 1) << bad << ": " << r.err;
  }
  const Result plant = run("--port 9000 --plant /dev/zero");
  EXPECT_EQ(plant.status, 1);
  EXPECT_NE(plant.err.find("/dev/zero: not a regular file"), std::string::npos) << plant.err;
  const Result key = run("--port 9000 --key /dev/zero");
  EXPECT_EQ(key.status, 1);
  EXPECT_NE(key.err.find("not a regular file"), std::string::npos) << key.err;
  EXPECT_EQ(run("--help").status, 0);
}

}  // namespace
}  // namespace robian
