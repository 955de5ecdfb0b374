// The link experiment's result (docs/experiment.md, "Over the link"): `improved.json` learnt and
// steered over robian-board on loopback, in real time, with the experiment's own pushes, steers
// as the same seed does in lockstep. The real binaries, end to end: a board process, `robian run
// --plant link --realtime`, and `robian run` in lockstep for the comparison.
//
// It takes the whole experiment, about 3.2 minutes of real time, and runs alone (RUN_SERIAL):
// the board and the controller share this machine's two cores with nothing else of the suite.
// Seed 13 is the one whose Z came closest to the bound over the link (0.94 of lockstep's); it was
// not tuned on.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "tests/app/board_process.h"
#include "tests/app/cli_harness.h"

namespace robian {
namespace {

using testing::slurp;

const std::string kConfig = std::string(ROBIAN_RESOURCES) + "/experiments/improved.json";
constexpr int kSeed = 13;

class LinkExperiment : public testing::CliTest {};

TEST_F(LinkExperiment, SteersOverTheLinkWithinTwentyPercentOfLockstepOnEveryAxis) {
  const std::string common =
      "run --config " + kConfig + " --seed " + std::to_string(kSeed) + " --identify-delay --quiet --no-trace";
  const Result lockstep = run(common + " --out " + path("lockstep"));
  ASSERT_EQ(lockstep.status, 0) << lockstep.err;

  testing::BoardProcess board(ROBIAN_BOARD, {"--client-pushes", "--realtime"});
  const Result linked =
      run(common + " --plant link --board 127.0.0.1:" + std::to_string(board.endpoint().port) +
          " --board-pushes --realtime --out " + path("link"));
  ASSERT_EQ(board.finish(), 0);
  ASSERT_EQ(linked.status, 0) << linked.err << "\nboard: " << board.output();

  const auto in_lockstep = nlohmann::json::parse(slurp(dir_ / "lockstep" / "report.json"));
  const auto over_link = nlohmann::json::parse(slurp(dir_ / "link" / "report.json"));
  EXPECT_EQ(over_link["link"]["pushes"], "the experiment's");
  std::printf("seed %d, reductions of RMS force against none, X / Y / Z:\n", kSeed);
  for (const char* axis : {"x", "y", "z"}) {
    const double link = over_link["reduction_rms_pct"][axis].get<double>();
    const double lock = in_lockstep["reduction_rms_pct"][axis].get<double>();
    std::printf("  %s: over the link %.1f %%, in lockstep %.1f %% (%.2f of it)\n", axis, link, lock,
                link / lock);
    EXPECT_GT(link, 0.0) << axis << ": worse than none over the link";
    EXPECT_GE(link, 0.8 * lock) << axis << ": over the link " << link << " %, in lockstep " << lock << " %";
  }
  // Learning ended on a set the guard trusts, and nothing tripped while the frozen network steered.
  const auto& guard = over_link["modes"]["closed_loop"]["learning"]["guard"];
  EXPECT_FALSE(guard["held_at_end"].get<bool>()) << guard.dump();
  EXPECT_EQ(guard["steering_trips"], 0) << guard.dump();
  std::printf("link: %s\nboard: %s", over_link["link"]["counters"].dump().c_str(), board.output().c_str());
}

}  // namespace
}  // namespace robian
