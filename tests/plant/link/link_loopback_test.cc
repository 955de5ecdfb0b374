// The link plant against the board emulator, on loopback, in real time: the handshake,
// commands applied and measurements flowing, the watchdog's hold and safe stop with an explicit
// re-arm, one client at a time, and authentication. Counts and states are asserted, never times.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include "plant/biped_config.h"

#include "tests/plant/link/board_thread.h"

namespace robian {
namespace {

using namespace std::chrono_literals;

using testing::drive;
using testing::drive_until;
using testing::drive_until_running;
using testing::wait_until;

// The board with a quick watchdog: hold after 50 ms, safe stop after 0.3 s.
struct Board : testing::BoardThread {
  explicit Board(BoardOptions o = {}) : BoardThread((o.watchdog_hold_s = 0.05, o.watchdog_stop_s = 0.3, o)) {}
};

LinkOptions options_for(const Board& b) {
  LinkOptions o;
  o.board = b.server.endpoint();
  o.connect_timeout_s = 2.0;
  return o;
}

TEST(LinkLoopback, CommandsMoveTheMassesAndMeasurementsComeBack) {
  Board board;
  LinkOptions o = options_for(board);
  o.rearm = RearmPolicy::kAfterHold;  // a stall of this thread on a loaded machine may hold the board
  LinkPlant plant(o);
  plant.connect();
  EXPECT_EQ(plant.state(), LinkState::kConnected);
  Command c;
  c.target = {0.02, 0.0, -0.01};
  drive(plant, c, 600);
  EXPECT_TRUE(drive_until(plant, c, [&] { return plant.board_state() == link::BoardState::kRunning; }));
  EXPECT_GT(plant.counters().received.load(), 300u);
  EXPECT_NEAR(plant.measure().encoder[0], 0.02, 2e-3);
  EXPECT_NEAR(plant.measure().encoder[2], -0.01, 2e-3);
  EXPECT_NEAR(plant.measure().wrench.force[1], 13.0 * 9.81, 1.0);         // the trunk's weight
  EXPECT_EQ(plant.measure().up, (std::array<double, 3>{0.0, 1.0, 0.0}));  // bolted down: never turns
  EXPECT_GT(plant.counters().rtt_s.load(), 0.0);
  EXPECT_GT(board.server.counters().commands_applied.load(), 30u);
  EXPECT_EQ(board.server.counters().malformed.load(), 0u);
}

// robian-board on the biped (its --plant a robian-biped file): the same protocol, the robot's
// masses moving on its legs, the trunk's weight at the sensor.
TEST(LinkLoopback, ABoardOnTheBipedServesItTheSameWay) {
  testing::BoardThread board(BoardOptions{},
                             load_plant_config(std::string(ROBIAN_RESOURCES) + "/plant/robian-biped.json"));
  LinkOptions o;
  o.board = board.server.endpoint();
  o.connect_timeout_s = 2.0;
  o.rearm = RearmPolicy::kAfterHold;
  LinkPlant plant(o);
  plant.connect();
  EXPECT_EQ(plant.state(), LinkState::kConnected);
  Command c;
  c.target = {0.02, 0.0, -0.01};
  drive(plant, c, 800);
  EXPECT_TRUE(drive_until(plant, c, [&] { return plant.board_state() == link::BoardState::kRunning; }));
  EXPECT_NEAR(plant.measure().encoder[0], 0.02, 2e-3);
  EXPECT_NEAR(plant.measure().encoder[2], -0.01, 2e-3);
  EXPECT_NEAR(plant.measure().wrench.force[1], 13.0 * 9.81, 2.0);  // the trunk's weight, on its legs
  EXPECT_FALSE(plant.measure().stance.known);                      // the stance is not on the wire
  // The inclinometer is: the robot leans a little over its masses' offset, and the client sees the
  // board's vertical, not the Y it would assume without one.
  const std::array<double, 3> up = plant.measure().up;
  EXPECT_NEAR(std::hypot(up[0], up[1], up[2]), 1.0, 1e-9);
  EXPECT_GT(up[1], 0.999);
  EXPECT_TRUE(up[0] != 0.0 || up[2] != 0.0);
  EXPECT_GT(board.server.counters().commands_applied.load(), 30u);
}

TEST(LinkLoopback, TheWatchdogHoldsThenStopsAndOnlyAReArmResumes) {
  Board board;
  LinkPlant plant(options_for(board));
  plant.connect();
  Command c;
  c.target = {0.03, 0.0, 0.0};
  ASSERT_TRUE(drive_until_running(plant, board.server, c));
  // Commands stop: the board holds past the 50 ms hold time, then stops past the 300 ms stop time.
  EXPECT_TRUE(wait_until([&] { return board.server.state() != link::BoardState::kRunning; }));
  EXPECT_GE(board.server.counters().holds.load(), 1u);
  EXPECT_TRUE(wait_until([&] { return board.server.state() == link::BoardState::kStopped; }));
  const auto applied = board.server.counters().commands_applied.load();
  drive(plant, c, 200);  // commands again, without ARM: still stopped
  EXPECT_EQ(board.server.state(), link::BoardState::kStopped);
  EXPECT_EQ(board.server.counters().commands_applied.load(), applied);
  plant.rearm();
  EXPECT_TRUE(drive_until_running(plant, board.server, c));
  EXPECT_GT(board.server.counters().commands_applied.load(), applied);
  EXPECT_GE(board.server.counters().rearms.load(), 2u);  // the first command armed it too
}

// A measurement taken while the board is not running says so (kStatusBoardHeld): it starts
// stopped, holds when commands stop, and only running measurements come without the flag.
TEST(LinkLoopback, MeasurementsOfABoardThatIsNotRunningSaySo) {
  Board board;
  LinkPlant plant(options_for(board));
  plant.connect();
  EXPECT_EQ(plant.board_state(), link::BoardState::kStopped);
  EXPECT_TRUE(plant.measure().status & kStatusBoardHeld);  // a board starts stopped
  Command c;
  c.target = {0.01, 0.0, 0.0};
  ASSERT_TRUE(drive_until_running(plant, board.server, c));
  EXPECT_TRUE(drive_until(plant, c, [&] { return !(plant.measure().status & kStatusBoardHeld); }));
  // Commands stop (this thread silent past the 50 ms hold time): the board holds, and the
  // measurements after that say so, under the manual policy until a re-arm.
  ASSERT_TRUE(wait_until([&] { return board.server.state() == link::BoardState::kHold; }));
  drive(plant, c, 30);
  EXPECT_TRUE(drive_until(plant, c, [&] { return plant.board_state() != link::BoardState::kRunning; }));
  EXPECT_TRUE(plant.measure().status & kStatusBoardHeld) << plant.status();
}

// A run that begins (resume(): the schedulers call it) arms a board that stopped on its own,
// under any policy but manual, which leaves it to its operator.
TEST(LinkLoopback, ARunThatBeginsArmsAStoppedBoardUnlessThePolicyIsManual) {
  for (RearmPolicy policy : {RearmPolicy::kAfterHold, RearmPolicy::kManual}) {
    SCOPED_TRACE(std::string(to_string(policy)));
    Board board;
    LinkOptions o = options_for(board);
    o.rearm = policy;
    LinkPlant plant(o);
    plant.connect();
    Command c;
    c.target = {0.01, 0.0, 0.0};
    ASSERT_TRUE(drive_until_running(plant, board.server, c));
    // Silent past the stop time: a safe stop, which the hold policy alone does not re-arm.
    ASSERT_TRUE(wait_until([&] { return board.server.state() == link::BoardState::kStopped; }));
    drive(plant, c, 200);
    ASSERT_EQ(board.server.state(), link::BoardState::kStopped);
    plant.resume();
    if (policy == RearmPolicy::kManual) {
      drive(plant, c, 300);
      EXPECT_EQ(board.server.state(), link::BoardState::kStopped);
    } else {
      EXPECT_TRUE(drive_until(plant, c, [&] { return board.server.state() == link::BoardState::kRunning; }))
          << plant.status();
    }
  }
}

// While a session is alive another client is refused; once it has ended in a safe stop, the
// board may be taken over.
TEST(LinkLoopback, OneClientAtATime) {
  Board board;
  LinkPlant first(options_for(board));
  first.connect();
  std::thread commanding([&] { drive(first, Command{}, 800); });
  std::this_thread::sleep_for(100ms);
  LinkOptions quick = options_for(board);
  quick.connect_timeout_s = 0.3;  // it asks again while busy, until then
  LinkPlant second(quick);
  try {
    second.connect();
    ADD_FAILURE() << "a second client got a session";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("busy"), std::string::npos) << e.what();
  }
  // A client that asks while the first is still there, and for longer than the first stays plus
  // the stop time (0.3 s), gets the board as soon as the first's session ends: the workbench's
  // Apply onto the board its previous session held.
  LinkPlant patient(options_for(board));  // 2 s
  EXPECT_NO_THROW(patient.connect());
  commanding.join();
  // The first client is gone: hold, then safe stop.
  ASSERT_TRUE(wait_until([&] { return board.server.state() == link::BoardState::kStopped; }));
  LinkPlant third(options_for(board));
  third.connect();
  drive(third, Command{}, 100);
  EXPECT_GT(third.counters().received.load(), 30u);
}

TEST(LinkLoopback, WithAKeyUntaggedAndWronglyTaggedClientsAreRefused) {
  link::Key key;
  key.bytes.fill(0x11);
  BoardOptions o;
  o.key = key;
  Board board(o);
  LinkOptions untagged = options_for(board);
  untagged.connect_timeout_s = 0.4;
  EXPECT_THROW(LinkPlant(untagged).connect(), std::runtime_error);
  EXPECT_GT(board.server.counters().bad_tag.load(), 0u);
  LinkOptions wrong = untagged;
  wrong.key = link::Key{};
  EXPECT_THROW(LinkPlant(wrong).connect(), std::runtime_error);
  LinkOptions right = options_for(board);
  right.key = key;
  LinkPlant plant(right);
  plant.connect();
  drive(plant, Command{}, 200);
  EXPECT_GT(plant.counters().received.load(), 100u);
  EXPECT_EQ(plant.counters().auth_failures.load(), 0u);
}

TEST(Endpoint, ParsesAndNamesBadAddresses) {
  const Endpoint e = Endpoint::parse("127.0.0.1:9000");
  EXPECT_EQ(e.port, 9000);
  EXPECT_EQ(e.to_string(), "127.0.0.1:9000");
  EXPECT_THROW(Endpoint::parse("localhost"), std::invalid_argument);
  EXPECT_THROW(Endpoint::parse("1.2.3:80"), std::invalid_argument);
  EXPECT_THROW(Endpoint::parse("127.0.0.1:0"), std::invalid_argument);
  EXPECT_THROW(Endpoint::parse("127.0.0.1:70000"), std::invalid_argument);
  EXPECT_THROW(Endpoint::parse("127.0.0.1:12ab"), std::invalid_argument);
  // An address to bind may ask for any free port; still nothing below 0 or past 65535.
  EXPECT_EQ(Endpoint::parse("127.0.0.1:0", 0).port, 0);
  EXPECT_THROW(Endpoint::parse("127.0.0.1:-1", 0), std::invalid_argument);
  EXPECT_THROW(Endpoint::parse("127.0.0.1:65536", 0), std::invalid_argument);
}

}  // namespace
}  // namespace robian
