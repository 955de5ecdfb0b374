// The board's session rules against peers that are not its client (docs/link-protocol.md,
// "Session"): a hello from an address that has not proved itself draws one reply no larger than
// itself and no stream; a stream ends when its client goes silent; a flood of hellos and garbage
// does not disturb a running session; stalls of the client recover by the re-arm policy. On
// loopback, in real time; counts and states are asserted, never durations.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <random>
#include <thread>

#include "tests/plant/link/board_thread.h"

namespace robian {
namespace {

using namespace std::chrono_literals;

#ifdef ROBIAN_SANITIZED
constexpr int kFloodPerSecond = 50000;
#else
constexpr int kFloodPerSecond = 200000;
#endif

using Board = testing::BoardThread;
using testing::wait_until;

BoardOptions quick_watchdog() {
  BoardOptions o;
  o.watchdog_hold_s = 0.05;
  o.watchdog_stop_s = 0.3;
  return o;
}

Command some_command() {
  Command c;
  c.target = {0.01, 0.0, 0.0};
  return c;
}

void drive(LinkPlant& plant, int ms) { testing::drive(plant, some_command(), ms); }

// Drives until `done`, for up to 3 s: what a loaded machine may reach late.
bool drive_until(LinkPlant& plant, const std::function<bool()>& done) {
  return testing::drive_until(plant, some_command(), done);
}

// A peer speaking the protocol by hand.
struct Peer {
  UdpSocket socket{Endpoint{0x7F000001, 0}};
  std::uint64_t counter = 0;
  std::size_t send(const Endpoint& to, const link::Payload& p) {
    std::uint8_t buffer[link::kMaxDatagram];
    const std::size_t n = link::encode(link::Message{++counter, p}, nullptr, buffer);
    socket.send_to(to, {buffer, n});
    return n;
  }
  // Every datagram that arrives within `ms`: their sizes and decoded messages.
  std::vector<std::pair<std::size_t, link::Message>> receive_for(int ms) {
    std::vector<std::pair<std::size_t, link::Message>> got;
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    ReceiveBatch batch(16, link::kMaxDatagram);
    while (std::chrono::steady_clock::now() < until) {
      const std::size_t count = socket.receive(batch, 5);
      for (std::size_t i = 0; i < count; ++i) {
        link::Message m;
        if (link::decode(batch.datagram(i), nullptr, m) == link::DecodeError::kOk)
          got.emplace_back(batch.datagram(i).size(), m);
      }
    }
    return got;
  }
};

TEST(UdpSocket, AnEmptyDatagramIsOneDatagramOfSizeZero) {
  UdpSocket a(Endpoint{0x7F000001, 0}), b(Endpoint{0x7F000001, 0});
  const std::uint8_t bytes[3] = {1, 2, 3};
  ASSERT_TRUE(a.send_to(b.local(), {}));
  ASSERT_TRUE(a.send_to(b.local(), bytes));
  ReceiveBatch batch(8, 2);
  std::vector<std::size_t> sizes;
  for (int tries = 0; sizes.size() < 2 && tries < 100; ++tries)
    for (std::size_t i = 0, n = b.receive(batch, 20); i < n; ++i) {
      sizes.push_back(batch.datagram(i).size());
      EXPECT_EQ(batch.from(i), a.local());
    }
  // The second, larger than the batch's 2 bytes, is cut at max_size + 1: a decoder refuses it.
  EXPECT_EQ(sizes, (std::vector<std::size_t>{0, 3}));
  EXPECT_EQ(b.receive(batch, 0), 0u);  // nothing more
}

// The board's open ack and the session's first measurements often arrive in one batch of the
// client's socket: connect() takes the measurements after the ack too, never drops them. A hand
// board lets a first connect() time out, then queues its ack and eight measurements in the
// client's socket before the second connect() reads: one batch, deterministically.
TEST(LinkSession, TheMeasurementsThatCameWithTheOpenAckAreTaken) {
  Peer board;
  LinkOptions o;
  o.board = board.socket.local();
  o.connect_timeout_s = 0.2;
  LinkPlant plant(o);
  EXPECT_THROW(plant.connect(), std::runtime_error);  // unanswered
  ReceiveBatch batch(16, link::kMaxDatagram);
  const std::size_t count = board.socket.receive(batch, 20);
  ASSERT_GT(count, 0u);
  link::Message m;
  ASSERT_EQ(link::decode(batch.datagram(0), nullptr, m), link::DecodeError::kOk);
  const auto* hello = std::get_if<link::Hello>(&m.payload);
  ASSERT_NE(hello, nullptr);
  const Endpoint client = batch.from(0);
  link::HelloAck ack;
  ack.client_id = hello->client_id;
  ack.flags = link::HelloAck::kOpen;
  ack.state = link::BoardState::kRunning;
  ack.cookie = 0x5eed;
  board.send(client, ack);
  for (std::uint64_t seq = 1; seq <= 8; ++seq) {
    link::Measurement meas;
    meas.seq = seq;
    meas.board_time_s = 0.001 * static_cast<double>(seq);
    board.send(client, meas);
  }
  EXPECT_NO_THROW(plant.connect());
  EXPECT_EQ(plant.counters().received.load(), 8u) << plant.status();
  EXPECT_EQ(plant.counters().lost.load(), 0u);
  EXPECT_DOUBLE_EQ(plant.measure().time, 0.008);
}

TEST(LinkSession, OneHelloDrawsOneReplyNoLargerThanItselfAndNoStream) {
  Board board(quick_watchdog());
  Peer peer;
  link::Hello hello;
  hello.client_id = 4242;
  const std::size_t sent = peer.send(board.server.endpoint(), hello);
  const auto got = peer.receive_for(400);
  ASSERT_EQ(got.size(), 1u);  // the challenge, and nothing after it
  EXPECT_LE(got[0].first, sent);
  const auto* ack = std::get_if<link::HelloAck>(&got[0].second.payload);
  ASSERT_NE(ack, nullptr);
  EXPECT_EQ(ack->flags & link::HelloAck::kOpen, 0u);
  EXPECT_EQ(board.server.counters().sessions.load(), 0u);
  EXPECT_EQ(board.server.counters().measurements_sent.load(), 0u);

  // Echoing the cookie proves the address: the session opens and measurements flow...
  hello.cookie = ack->cookie;
  peer.send(board.server.endpoint(), hello);
  const auto streamed = peer.receive_for(200);
  EXPECT_GT(streamed.size(), 20u);  // 1 kHz: about 200 (46 in 100 ms under ctest -j2 once)
  EXPECT_EQ(board.server.counters().sessions.load(), 1u);
  // ...until the peer has been silent for the stop time (0.3 s): then the stream ends.
  std::this_thread::sleep_for(400ms);
  (void)peer.receive_for(20);  // what was on its way
  EXPECT_TRUE(peer.receive_for(200).empty());
  EXPECT_EQ(board.server.counters().streams_ended.load(), 1u);
}

TEST(LinkSession, TheStreamEndsOnASafeStopAndTheClientResumesIt) {
  Board board(quick_watchdog());
  LinkOptions o;
  o.board = board.server.endpoint();
  LinkPlant plant(o);
  plant.connect();
  ASSERT_TRUE(testing::drive_until_running(plant, board.server, some_command()));
  // The client silent past the stop time (0.3 s): safe stop.
  EXPECT_TRUE(wait_until([&] { return board.server.state() == link::BoardState::kStopped; }));
  const auto sent = board.server.counters().measurements_sent.load();
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(board.server.counters().measurements_sent.load(), sent);  // no stream to a silent client
  EXPECT_GE(board.server.counters().streams_ended.load(), 1u);
  drive(plant, 300);  // it comes back: the stream resumes, the board stays stopped (manual policy)
  EXPECT_TRUE(
      drive_until(plant, [&] { return board.server.counters().measurements_sent.load() > sent + 100; }));
  EXPECT_EQ(plant.board_state(), link::BoardState::kStopped);
}

// A stall of the client (its thread not scheduled) past the hold time holds the board; past the
// stop time it stops it. The policy says whether the client re-arms by itself.
TEST(LinkSession, AClientStallRecoversByThePolicy) {
  struct Case {
    RearmPolicy policy;
    int stall_ms;
    link::BoardState after;
  };
  for (const Case& c : {Case{RearmPolicy::kManual, 120, link::BoardState::kHold},
                        Case{RearmPolicy::kAfterHold, 120, link::BoardState::kRunning},
                        Case{RearmPolicy::kAfterHold, 500, link::BoardState::kStopped},
                        Case{RearmPolicy::kAfterStop, 500, link::BoardState::kRunning}}) {
    SCOPED_TRACE(std::string(to_string(c.policy)) + ", stall " + std::to_string(c.stall_ms) + " ms");
    Board board(quick_watchdog());
    LinkOptions o;
    o.board = board.server.endpoint();
    o.rearm = c.policy;
    LinkPlant plant(o);
    plant.connect();
    ASSERT_TRUE(testing::drive_until_running(plant, board.server, some_command()));
    std::this_thread::sleep_for(std::chrono::milliseconds(c.stall_ms));
    // The watchdog saw the stall (the board counts its own stalls out, so it may see it late).
    EXPECT_TRUE(wait_until([&] { return board.server.state() != link::BoardState::kRunning; }));
    drive(plant, 300);  // the policy has had its chance; then the state it leads to, by 3 s at most
    EXPECT_TRUE(
        drive_until(plant, [&] { return board.server.state() == c.after && plant.board_state() == c.after; }))
        << board.server.summary() << " / " << plant.status();
  }
}

// The board process restarts (a new cookie key, its counters from 1): the client is challenged
// again, answers, and a new session starts, re-armed by the stop policy.
TEST(LinkSession, AClientFindsARestartedBoardAgain) {
  auto board = std::make_unique<Board>(quick_watchdog());
  const Endpoint at = board->server.endpoint();
  LinkOptions o;
  o.board = at;
  o.rearm = RearmPolicy::kAfterStop;
  LinkPlant plant(o);
  plant.connect();
  ASSERT_TRUE(testing::drive_until_running(plant, board->server, some_command()));
  board.reset();
  EXPECT_TRUE(drive_until(plant, [&] { return plant.state() == LinkState::kLost; }));  // nobody there
  BoardOptions again = quick_watchdog();
  again.bind = at;
  board = std::make_unique<Board>(again);
  drive(plant, 600);
  EXPECT_TRUE(drive_until(plant, [&] {
    return plant.state() == LinkState::kConnected && board->server.state() == link::BoardState::kRunning &&
           board->server.counters().commands_applied.load() > 20;
  }));
  EXPECT_EQ(board->server.counters().sessions.load(), 1u);
  EXPECT_EQ(board->server.state(), link::BoardState::kRunning);
  EXPECT_GT(board->server.counters().commands_applied.load(), 20u);  // one every 10 ms
  EXPECT_GE(plant.counters().challenges.load(), 2u);                 // at connect, and from the new board
}

// A client silent past the stop time loses the board to another; when that one goes, the first
// is told its id belongs to an old session and comes back under a new one.
TEST(LinkSession, AClientThatLostTheBoardToAnotherComesBackUnderANewId) {
  Board board(quick_watchdog());
  LinkOptions o;
  o.board = board.server.endpoint();
  LinkPlant first(o);
  first.connect();
  drive(first, 100);
  auto stopped = [&] { return board.server.state() == link::BoardState::kStopped; };
  ASSERT_TRUE(wait_until(stopped));  // silent past the stop time: the session is dormant
  {
    LinkPlant second(o);
    second.connect();
    drive(second, 100);
  }
  ASSERT_TRUE(wait_until(stopped));  // the second is gone too
  drive(first, 600);
  EXPECT_TRUE(drive_until(first, [&] { return first.state() == LinkState::kConnected; }));
  EXPECT_GE(first.counters().refusals.load(), 1u);  // "client_id already used"
  EXPECT_EQ(board.server.counters().sessions.load(), 3u);
}

// A bounded loopback flood: valid hellos (each a new client id, half with a made-up cookie) and
// garbage, 200 000 a second for 1.5 s, while a client drives its session. (Built with the
// sanitizers, which make decoding several times slower, the flood is 50 000 a second: that build
// checks the board's memory under a flood; this one, its throughput.) The session keeps running and the
// flooder gets back at most the rate-limited replies, never more bytes than it sent.
TEST(LinkSession, AFloodOfHellosAndGarbageDoesNotStopARunningSession) {
  Board board;  // the default watchdog: hold 50 ms, stop 0.5 s
  LinkOptions o;
  o.board = board.server.endpoint();
  o.rearm = RearmPolicy::kAfterHold;  // a stall of this thread on a loaded machine is not the flood's
  LinkPlant plant(o);
  plant.connect();
  ASSERT_TRUE(testing::drive_until_running(plant, board.server, some_command()));
  const auto applied_before = board.server.counters().commands_applied.load();
  const auto sent_before = plant.counters().sent.load();

  std::atomic<bool> flooding{true};
  std::uint64_t flood_datagrams = 0, flood_bytes = 0;
  double flood_seconds = 0;
  std::thread flooder([&] {
    Peer peer;
    std::mt19937 rng(7);
    std::uint8_t garbage[84];
    const auto start = std::chrono::steady_clock::now();
    const auto until = start + 1500ms;
    for (std::uint64_t i = 0; std::chrono::steady_clock::now() < until; ++i) {
      // kFloodPerSecond at most: wait when ahead of that.
      while (std::chrono::steady_clock::now() <
             start + std::chrono::nanoseconds(static_cast<std::int64_t>(i) * 1000000000 / kFloodPerSecond)) {
      }
      if (i % 2 == 0) {
        link::Hello h;
        h.client_id = static_cast<std::uint32_t>(i + 1000);
        h.cookie = i % 4 == 0 ? rng() : 0;
        flood_bytes += peer.send(board.server.endpoint(), h);
      } else if (i % 4 == 1) {  // empty datagrams, which once ended the board's reading for the step
        peer.socket.send_to(board.server.endpoint(), {});
      } else {
        for (auto& b : garbage) b = static_cast<std::uint8_t>(rng());
        peer.socket.send_to(board.server.endpoint(), {garbage, sizeof garbage});
        flood_bytes += sizeof garbage;
      }
      ++flood_datagrams;
    }
    flood_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // What came back to the flooder: the challenges and refusals the rate limit let through.
    std::uint64_t replies = 0, reply_bytes = 0;
    for (const auto& [n, m] : peer.receive_for(50)) ++replies, reply_bytes += n;
    EXPECT_LE(replies, static_cast<std::uint64_t>(100 * flood_seconds + 20 + 1));
    EXPECT_LE(reply_bytes, flood_bytes);
    std::printf("flood: %llu datagrams in %.2f s (%.0f a second), %llu replies back (%llu bytes for %llu)\n",
                static_cast<unsigned long long>(flood_datagrams), flood_seconds,
                static_cast<double>(flood_datagrams) / flood_seconds,
                static_cast<unsigned long long>(replies), static_cast<unsigned long long>(reply_bytes),
                static_cast<unsigned long long>(flood_bytes));
    flooding = false;
  });
  int lost_samples = 0, not_running = 0, samples = 0;
  while (flooding.load()) {
    Command c;
    c.target = {0.01, 0.0, 0.0};
    plant.advance(c);
    lost_samples += plant.state() == LinkState::kLost;
    not_running += board.server.state() != link::BoardState::kRunning;
    ++samples;
    std::this_thread::sleep_for(1ms);
  }
  flooder.join();
  const auto& k = board.server.counters();
  const auto applied = k.commands_applied.load() - applied_before;
  const auto sent = plant.counters().sent.load() - sent_before;
  std::printf(
      "during the flood: client sent %llu, board applied %llu (late %llu), session samples lost %d, "
      "board not running %d; board: %s\n",
      static_cast<unsigned long long>(sent), static_cast<unsigned long long>(applied),
      static_cast<unsigned long long>(k.commands_late.load()), lost_samples, not_running,
      board.server.summary().c_str());
  // A flood, even on a loaded machine (the sending thread shares two cores with the board's).
  EXPECT_GT(static_cast<double>(flood_datagrams) / flood_seconds, kFloodPerSecond / 10.0);
  EXPECT_EQ(board.server.state(), link::BoardState::kRunning);
  EXPECT_EQ(k.sessions.load(), 1u);  // nobody took it
  // Measured on a quiet machine: no sample lost, the board running throughout. The margins are
  // for a loaded one, where this thread itself may miss 30 ms.
  EXPECT_LE(lost_samples, samples / 20);
  EXPECT_LE(not_running, samples / 20);
  // Applied of those sent: 99-100 % quiet, 100 % beside stress-ng --cpu 2 (three runs). With the
  // system's default receive buffer, before the board asked for 4 MiB, the kernel dropped part of
  // the flood there, commands among it: 69-88 % in four runs.
  EXPECT_GE(applied, sent * 9 / 10);
}

}  // namespace
}  // namespace robian
