// Stalls of the board: a real robian-board process is stopped (SIGSTOP) for a while, as a
// scheduler or a debugger would stop it, then continued, while a link plant drives it. The late
// rule and the watchdog run on the board's own clock, so after the stall the board applies the
// fresh commands again at once: no HOLD for good, no manual re-arm. Its summary at exit names
// every counter it keeps.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>

#include "plant/link/link_plant.h"
#include "plant/link/udp_socket.h"
#include "tests/app/board_process.h"
#include "tests/plant/link/board_thread.h"

namespace robian {
namespace {

using namespace std::chrono_literals;
using testing::BoardProcess;

void drive(LinkPlant& plant, int ms) { testing::drive_changing(plant, ms); }

// Drives until the board runs and the link is up, for 3 s at most: a stall of this thread on a
// loaded machine may have held the board a moment, which the re-arm policy mends.
bool drive_until_up(LinkPlant& plant) {
  return testing::drive_until(plant, Command{}, [&] {
    return plant.board_state() == link::BoardState::kRunning && plant.state() == LinkState::kConnected;
  });
}

TEST(BoardStall, TheBoardKeepsApplyingCommandsAfterItsThreadStalls) {
  for (int stall_ms : {100, 1000}) {  // beyond the hold time; beyond the stop time
    SCOPED_TRACE("stall " + std::to_string(stall_ms) + " ms");
    BoardProcess board(ROBIAN_BOARD);
    LinkOptions o;
    o.board = board.endpoint();
    o.rearm = RearmPolicy::kAfterHold;  // for a stall of this thread on a loaded machine
    LinkPlant plant(o);
    plant.connect();
    drive(plant, 300);
    ASSERT_TRUE(drive_until_up(plant));
    const auto sent_before_stall = plant.counters().sent.load();
    board.pause();
    drive(plant, stall_ms);
    board.resume();
    const long sent_in_stall = static_cast<long>(plant.counters().sent.load() - sent_before_stall);
    const auto sent_before = plant.counters().sent.load();
    drive(plant, 1000);
    const auto sent_after = plant.counters().sent.load() - sent_before;
    EXPECT_TRUE(drive_until_up(plant)) << plant.status();
    ASSERT_EQ(board.finish(), 0);
    const std::string summary = board.output();
    std::printf("stall %d ms: %lu commands sent after it; board: %s", stall_ms,
                static_cast<unsigned long>(sent_after), summary.substr(summary.find('\n') + 1).c_str());
    // Every counter the board keeps is in its summary.
    for (const char* name : {"datagrams", "commands applied", "stale", "late", "malformed", "bad tags",
                             "replayed", "from unexpected senders", "measurements sent", "holds", "stops",
                             "re-arms", "sessions", "cookie challenges", "busy", "replies suppressed",
                             "streams ended", "stalls", "receive budget hits"})
      EXPECT_NE(summary.find(std::string(" ") + name), std::string::npos) << name;
    // All but the commands that waited out the stall in the board's socket were applied: those
    // are late (older than the hold time when the board read them), the rest went through.
    const long sent_total = static_cast<long>(plant.counters().sent.load());
    EXPECT_GE(board.counter("commands applied"), (sent_total - sent_in_stall) * 9 / 10);
    EXPECT_LE(board.counter("late"), sent_in_stall);
    EXPECT_GT(static_cast<long>(sent_after), 500);  // the client went on driving after the stall
    EXPECT_GE(board.counter("stalls"), 1);
  }
}

// A stall that stops the board in the middle of a step, between reading its clock and reading
// its socket, once made every fresh command look late for the late rule's whole reference time
// (seen under ctest -j2 beside stress-ng: 900 of 901 late, then HOLD and safe stop). A flood of
// garbage keeps the board reading its socket for most of each step, so stalls land there; it
// pauses with the board, so the commands sent in the stall find room in the board's socket.
TEST(BoardStall, StallsInTheMiddleOfAStepDoNotMakeFreshCommandsLate) {
  BoardProcess board(ROBIAN_BOARD);
  LinkOptions o;
  o.board = board.endpoint();
  o.rearm = RearmPolicy::kAfterHold;
  LinkPlant plant(o);
  plant.connect();
  std::atomic<bool> flooding{true}, paused{false};
  std::thread flooder([&] {
    UdpSocket socket{Endpoint{0x7F000001, 0}};
    std::mt19937 rng(11);
    std::uint8_t garbage[84];
    while (flooding.load()) {
      if (paused.load()) {
        std::this_thread::sleep_for(1ms);
        continue;
      }
      for (auto& b : garbage) b = static_cast<std::uint8_t>(rng());
      socket.send_to(board.endpoint(), garbage);
    }
  });
  drive(plant, 200);
  long sent_in_stalls = 0;
  for (int i = 0; i < 8; ++i) {
    const auto before = plant.counters().sent.load();
    paused = true;
    board.pause();
    drive(plant, 100);
    board.resume();
    paused = false;
    sent_in_stalls += static_cast<long>(plant.counters().sent.load() - before);
    drive(plant, 150);
  }
  drive(plant, 300);  // the last commands are fresh: the board follows them
  flooding = false;
  flooder.join();
  EXPECT_TRUE(drive_until_up(plant)) << plant.status();
  ASSERT_EQ(board.finish(), 0);
  const std::string summary = board.output();
  std::printf("%ld commands sent in the stalls; board: %s", sent_in_stalls,
              summary.substr(summary.find('\n') + 1).c_str());
  EXPECT_LE(board.counter("late"), sent_in_stalls);
  EXPECT_EQ(board.counter("stops"), 0);
}

}  // namespace
}  // namespace robian
