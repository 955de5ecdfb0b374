// The board session's rules (docs/link-protocol.md, "Rules") on a made-up clock: each defect an
// independent client found, reproduced, and the rules as properties over random scripts.
#include <gtest/gtest.h>

#include <random>

#include "tests/plant/link/session_rig.h"

namespace robian {
namespace {

using testing::datagram;
using testing::HonestClient;
using testing::kClientAddress;
using testing::SessionRig;

std::array<std::uint8_t, 16> cookie_key() {
  std::array<std::uint8_t, 16> k{};
  k.fill(0x11);
  return k;
}

// A rig whose client has opened its session and commands the board running towards `target`.
struct Running {
  explicit Running(BoardOptions o = {}, double measurement_period_s = 0.001) : rig(o, cookie_key()) {
    client.measurement_period_s = measurement_period_s;
    for (int i = 0; i < 2 && !client.open; ++i) {
      rig.deliver(client.hello(), kClientAddress);
      client.read_replies(rig);
    }
    EXPECT_TRUE(client.open);
    run_for(0.1, {0.05, 0.0, 0.0});
    EXPECT_EQ(rig.session.state(), link::BoardState::kRunning);
  }
  // Commands every 10 ms for `seconds`, read as they are sent; `flags` on each command.
  void run_for(double seconds, const std::array<double, 3>& target, std::uint32_t flags = 0) {
    for (int k = 0; k < static_cast<int>(seconds / testing::kStep + 0.5); ++k) {
      client.read_replies(rig);
      if (k % 10 == 0) command(target, flags);
      rig.step();
    }
  }
  void command(const std::array<double, 3>& target, std::uint32_t flags = 0, double time_shift = 0) {
    link::Command c;
    c.seq = ++client.seq;
    c.time_s = rig.now - 900.0 + time_shift;
    c.target = target;
    c.flags = flags;
    if (auto_arm && client.seen != link::BoardState::kRunning && !(flags & link::Command::kHold))
      c.flags |= link::Command::kArm;
    client.targets[c.seq] = target;
    rig.deliver(datagram(++client.counter, c, nullptr), kClientAddress);
  }
  std::uint64_t measurements_to_client() const {
    std::uint64_t n = 0;
    for (const auto& s : rig.sent)
      n += s.to == kClientAddress && std::holds_alternative<link::Measurement>(s.message.payload);
    return n;
  }
  SessionRig rig;
  HonestClient client;
  bool auto_arm = true;  // ARM while the board last heard of is not running, as LinkPlant does
};

// The command ticks count a tick that found no newer command and the commands overtaken before a
// tick took them, only while running.
TEST(BoardSession, TheCommandTicksCountWhatTheyMissedAndWhatWasOvertaken) {
  Running r;
  const auto& c = r.rig.counters;
  auto period = [&](int commands) {  // one command period of the board: commands, steps, its tick
    for (int i = 0; i < commands; ++i) r.command({0.02, 0.0, 0.0});
    for (int k = 0; k < 10; ++k) r.rig.step();
    r.rig.session.command_tick();
  };
  period(1);  // the first tick sets the reference
  for (int i = 0; i < 20; ++i) period(1);
  EXPECT_EQ(c.ticks_without_command, 0u);
  EXPECT_EQ(c.commands_overtaken, 0u);
  period(0);  // a command late for its tick...
  period(2);  // ... comes with the next: that tick took the newer
  EXPECT_EQ(c.ticks_without_command, 1u);
  EXPECT_EQ(c.commands_overtaken, 1u);
  period(3);
  EXPECT_EQ(c.commands_overtaken, 3u);
  for (int i = 0; i < 20; ++i) period(0);  // silence: the ticks miss until the watchdog holds
  ASSERT_EQ(r.rig.session.state(), link::BoardState::kHold);
  EXPECT_GE(c.ticks_without_command, 4u);
  EXPECT_LE(c.ticks_without_command, 7u);  // none once held
}

// A missed tick (status bit 4 of one board step) is told by the next measurement sent, at any
// measurement period: with one measurement per 10 steps, a client would otherwise see it only
// when it fell on a step that is sent.
TEST(BoardSession, AMissedTickIsToldByTheNextMeasurementSent) {
  for (double period : {0.001, 0.01}) {
    SCOPED_TRACE(period);
    Running r({}, period);
    const std::size_t from = r.rig.sent.size();
    for (int k = 0; k < 30; ++k) {
      link::Measurement m;
      m.board_time_s = r.rig.now;
      if (k == 13) m.status = kStatusTickMissed;  // a step that a 10 ms period does not send
      r.rig.session.publish(m);
      r.rig.now += testing::kStep;
    }
    int sent = 0, told = 0;
    for (std::size_t i = from; i < r.rig.sent.size(); ++i)
      if (const auto* m = std::get_if<link::Measurement>(&r.rig.sent[i].message.payload)) {
        ++sent;
        told += (m->status & kStatusTickMissed) != 0;
      }
    EXPECT_EQ(sent, period == 0.001 ? 30 : 3);
    EXPECT_EQ(told, 1);
  }
}

// ... and only to the session it happened in: a client that opens a new session from the same
// address is not told of a tick missed before its hello.
TEST(BoardSession, AMissedTickIsNotToldToTheNextSession) {
  Running r({}, 0.01);
  for (int k = 0; k < 15; ++k) {  // the missed tick falls between two measurements sent
    link::Measurement m;
    m.board_time_s = r.rig.now;
    if (k == 13) m.status = kStatusTickMissed;
    r.rig.session.publish(m);
    r.rig.now += testing::kStep;
  }
  HonestClient next;
  next.id = r.client.id + 1;
  next.measurement_period_s = 0.01;
  for (int i = 0; i < 2 && !next.open; ++i) {
    next.read = r.rig.sent.size();
    r.rig.deliver(next.hello(), kClientAddress);
    next.read_replies(r.rig);
  }
  ASSERT_TRUE(next.open);
  const std::size_t from = r.rig.sent.size();
  for (int k = 0; k < 30; ++k) {
    link::Measurement m;
    m.board_time_s = r.rig.now;
    r.rig.session.publish(m);
    r.rig.now += testing::kStep;
  }
  int sent = 0;
  for (std::size_t i = from; i < r.rig.sent.size(); ++i)
    if (const auto* m = std::get_if<link::Measurement>(&r.rig.sent[i].message.payload)) {
      ++sent;
      EXPECT_EQ(m->status & kStatusTickMissed, 0u) << "measurement " << sent;
    }
  EXPECT_EQ(sent, 3);
}

TEST(BoardSession, EmptyDatagramsAreMalformedAndChangeNothing) {
  Running r;
  const auto applied = r.rig.counters.commands_applied.load();
  for (int k = 0; k < 100; ++k) {
    for (int i = 0; i < 100; ++i) r.rig.deliver({}, i % 2 ? kClientAddress : Endpoint{0x0A000001, 9});
    r.run_for(0.01, {0.02, 0.0, 0.0});
  }
  EXPECT_EQ(r.rig.counters.malformed, 10000u);
  EXPECT_EQ(r.rig.counters.commands_applied - applied, 100u);  // every command of the second
  EXPECT_EQ(r.rig.session.state(), link::BoardState::kRunning);
}

TEST(BoardSession, AHoldCommandHoldsTheMassesWhereTheyAreUntilAnArm) {
  Running r;
  r.run_for(0.3, {0.1, 0.0, 0.0});  // moving towards 0.1 m at 0.1 m/s
  const auto echo = r.rig.session.last_applied();
  r.command({0.1, 0.0, 0.0}, link::Command::kHold);
  const auto latched = r.rig.masses;
  EXPECT_GT(latched[0], 0.01);
  EXPECT_LT(latched[0], 0.09);  // still on its way
  r.run_for(0.2, {0.1, 0.0, 0.0}, link::Command::kHold);
  EXPECT_EQ(r.rig.session.state(), link::BoardState::kHold);
  EXPECT_EQ(r.rig.masses, latched);
  EXPECT_EQ(r.rig.session.last_applied(), echo);  // nothing applied, nothing echoed
  r.auto_arm = false;
  r.run_for(0.05, {0.1, 0.0, 0.0});  // plain commands do not leave HOLD...
  EXPECT_EQ(r.rig.session.state(), link::BoardState::kHold);
  EXPECT_EQ(r.rig.masses, latched);
  r.command({0.1, 0.0, 0.0}, link::Command::kArm);  // ... ARM does
  EXPECT_EQ(r.rig.session.state(), link::BoardState::kRunning);
  EXPECT_EQ(r.rig.session.last_applied(), r.client.seq);
}

TEST(BoardSession, TheEchoNamesOnlyAppliedCommands) {
  BoardOptions o;
  Running r(o);
  // In HOLD (the watchdog's), commands without ARM are received and not applied.
  for (int k = 0; k < 80; ++k) r.rig.step();
  ASSERT_EQ(r.rig.session.state(), link::BoardState::kHold);
  const auto echo = r.rig.session.last_applied();
  r.auto_arm = false;  // a client that does not know it must re-arm
  r.run_for(0.05, {0.03, 0.0, 0.0});
  EXPECT_EQ(r.rig.session.last_applied(), echo);
  EXPECT_EQ(r.rig.counters.commands_unapplied, 5u);
  // Stopped: the same.
  for (int k = 0; k < 600; ++k) r.rig.step();
  ASSERT_EQ(r.rig.session.state(), link::BoardState::kStopped);
  r.rig.deliver(r.client.hello(), kClientAddress);  // resume the stream
  r.run_for(0.05, {0.03, 0.0, 0.0});
  EXPECT_EQ(r.rig.session.last_applied(), echo);
  for (const auto& s : r.rig.sent) {
    if (const auto* m = std::get_if<link::Measurement>(&s.message.payload)) {
      EXPECT_TRUE(m->last_applied_command == 0 || r.client.targets.count(m->last_applied_command));
    }
  }
}

TEST(BoardSession, OneCommandStampedInTheFutureMakesNoOtherLate) {
  for (double shift : {1000.0, 0.2}) {
    Running r;
    r.run_for(0.5, {0.02, 0.0, 0.0});
    r.command({0.02, 0.0, 0.0}, 0, shift);  // the client's clock glitches once
    r.rig.step();
    const auto applied = r.rig.counters.commands_applied.load();
    r.run_for(2.0, {0.02, 0.0, 0.0});
    EXPECT_EQ(r.rig.counters.commands_late, 0u) << shift;
    EXPECT_EQ(r.rig.counters.commands_applied - applied, 200u) << shift;
    EXPECT_EQ(r.rig.session.state(), link::BoardState::kRunning) << shift;
  }
}

TEST(BoardSession, CommandsDelayedForGoodAreStillLate) {
  Running r;
  r.run_for(0.5, {0.02, 0.0, 0.0});
  // From now on every command is delivered 100 ms after it was sent (its stamp 100 ms old).
  for (int k = 0; k < 500; ++k) {
    r.client.read_replies(r.rig);
    if (k % 10 == 0) r.command({0.02, 0.0, 0.0}, 0, -0.1);
    r.rig.step();
  }
  EXPECT_GE(r.rig.counters.commands_late, 40u);  // late until the reference moves, within 2 s
}

TEST(BoardSession, ADormantStreamResumesOnlyOnTheClientsHelloWithItsCookie) {
  Running r;
  for (int k = 0; k < 600; ++k) r.rig.step();  // the client silent past the stop time
  ASSERT_FALSE(r.rig.session.streaming());
  const auto before = r.measurements_to_client();
  // A heartbeat and a command bearing the client's address (spoofed: no key, a newer counter).
  link::Heartbeat hb;
  hb.seq = 1;
  hb.time_s = 1.0;
  r.rig.deliver(datagram(r.client.counter + 5, hb, nullptr), kClientAddress);
  r.command({0.0, 0.0, 0.0});
  for (int k = 0; k < 1000; ++k) r.rig.step();
  EXPECT_EQ(r.measurements_to_client(), before);
  EXPECT_EQ(r.rig.counters.dormant, 2u);
  // Its hello without the cookie draws a challenge, with it the stream.
  const auto cookie = r.client.cookie;
  r.client.cookie = 0;
  r.rig.deliver(r.client.hello(), kClientAddress);
  r.rig.step();
  EXPECT_EQ(r.measurements_to_client(), before);
  r.client.cookie = cookie;
  r.rig.deliver(r.client.hello(), kClientAddress);
  r.rig.step();
  EXPECT_EQ(r.measurements_to_client(), before + 1);
}

// A client that comes back under a new id (its counter going on, as LinkPlant's does): an ARM
// command of its earlier session, replayed into the new one, is refused.
TEST(BoardSession, ANewSessionRefusesTheDatagramsOfAnEarlierOne) {
  Running r;
  link::Command old;
  old.seq = ++r.client.seq;
  old.time_s = r.rig.now - 900.0;
  old.target = {0.07, 0.0, 0.0};
  old.flags = link::Command::kArm;
  const auto recorded = datagram(++r.client.counter, old, nullptr);
  r.rig.deliver(recorded, kClientAddress);
  for (int k = 0; k < 600; ++k) r.rig.step();  // silent past the stop time: stopped
  ASSERT_EQ(r.rig.session.state(), link::BoardState::kStopped);
  r.client.id = 78, r.client.cookie = 0, r.client.open = false;
  for (int i = 0; i < 2 && !r.client.open; ++i) {
    r.rig.deliver(r.client.hello(), kClientAddress);
    r.client.read_replies(r.rig);
  }
  ASSERT_TRUE(r.client.open);
  ASSERT_EQ(r.rig.counters.sessions, 2u);
  const auto replayed = r.rig.counters.replayed.load();
  r.rig.deliver(recorded, kClientAddress);
  EXPECT_EQ(r.rig.counters.replayed, replayed + 1);
  EXPECT_EQ(r.rig.session.state(), link::BoardState::kStopped);
  EXPECT_EQ(r.rig.session.last_applied(), 0u);
}

TEST(BoardSession, TheSessionsOwnHelloWithAWrongCookieIsChallenged) {
  Running r;
  r.client.cookie ^= 0x5555;
  const auto sessions = r.rig.counters.sessions.load();
  r.rig.deliver(r.client.hello(), kClientAddress);
  const auto& ack = std::get<link::HelloAck>(r.rig.sent.back().message.payload);
  EXPECT_EQ(ack.flags & link::HelloAck::kOpen, 0u);
  EXPECT_EQ(r.rig.counters.sessions, sessions);
}

TEST(BoardSession, TheHellosAxesAndMeasurementPeriodAreGranted) {
  SessionRig rig(BoardOptions{}, cookie_key());
  HonestClient client;
  const auto hello = [&] {
    link::Hello h;
    h.client_id = client.id;
    h.cookie = client.cookie;
    h.axes = 0b001;
    h.measurement_period_s = 0.005;
    return datagram(++client.counter, h, nullptr);
  };
  rig.deliver(hello(), kClientAddress);
  client.read_replies(rig);
  rig.deliver(hello(), kClientAddress);
  const auto& ack = std::get<link::HelloAck>(rig.sent.back().message.payload);
  ASSERT_TRUE(ack.flags & link::HelloAck::kOpen);
  EXPECT_EQ(ack.axes, 0b001);
  EXPECT_DOUBLE_EQ(ack.measurement_period_s, 0.005);
  link::Command c;
  c.seq = 1;
  c.time_s = 1.0;
  c.target = {0.1, 0.1, 0.1};
  c.flags = link::Command::kArm;
  rig.deliver(datagram(++client.counter, c, nullptr), kClientAddress);
  for (int k = 0; k < 40; ++k) rig.step();
  EXPECT_EQ(rig.session.targets(), (std::array<double, 3>{0.1, 0.0, 0.0}));
  std::size_t measurements = 0;
  for (const auto& s : rig.sent) measurements += std::holds_alternative<link::Measurement>(s.message.payload);
  EXPECT_EQ(measurements, 8u);  // one every 5 steps
}

TEST(BoardSession, AHelloWhoseCommandPeriodTheWatchdogWouldHoldOnIsRefused) {
  SessionRig rig(BoardOptions{}, cookie_key());
  HonestClient client;
  for (int i = 0; i < 2; ++i) {
    link::Hello h;
    h.client_id = client.id;
    h.cookie = client.cookie;
    h.command_period_s = 0.05;  // the board holds after 0.05 s without a command
    rig.deliver(datagram(++client.counter, h, nullptr), kClientAddress);
    client.read_replies(rig);
  }
  const auto* e = std::get_if<link::Error>(&rig.sent.back().message.payload);
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->code, link::Error::kNotGranted);
  EXPECT_EQ(rig.counters.sessions, 0u);
}

// A board whose boards tick every 10 ms opens a session only to a client that commands every 10 ms.
TEST(BoardSession, AHelloWhoseCommandPeriodIsNotTheBoardsTickIsRefused) {
  BoardOptions o;
  o.command_tick_s = 0.01;
  for (double period : {0.02, 0.005, 0.0100001, 0.01}) {
    SessionRig rig(o, cookie_key());
    HonestClient client;
    for (int i = 0; i < 2; ++i) {
      link::Hello h;
      h.client_id = client.id;
      h.cookie = client.cookie;
      h.command_period_s = period;
      rig.deliver(datagram(++client.counter, h, nullptr), kClientAddress);
      client.read_replies(rig);
    }
    if (period == 0.01) {
      EXPECT_EQ(rig.counters.sessions, 1u);
      continue;
    }
    const auto* e = std::get_if<link::Error>(&rig.sent.back().message.payload);
    ASSERT_NE(e, nullptr) << period;
    EXPECT_EQ(e->code, link::Error::kNotGranted);
    EXPECT_NE(std::string(e->text.data()).find("boards tick every 0.01 s"), std::string::npos)
        << e->text.data();
    EXPECT_EQ(rig.counters.sessions, 0u) << period;
  }
}

// An emulator that takes its client's pushes (robian-board --client-pushes) says so in its ack, and
// applies the newest push, in any state, until its client has been silent for the hold time; a
// board that takes none counts them and applies nothing.
TEST(BoardSession, TheClientsPushesApplyOnlyOnABoardThatTakesThem) {
  auto push = [](Running& r, std::uint64_t seq, const std::array<double, 3>& force) {
    r.rig.deliver(datagram(++r.client.counter, link::Push{seq, r.rig.now - 900.0, force}, nullptr),
                  kClientAddress);
  };
  auto acked_pushes = [](const SessionRig& rig) {
    for (auto it = rig.sent.rbegin(); it != rig.sent.rend(); ++it)
      if (const auto* ack = std::get_if<link::HelloAck>(&it->message.payload))
        return (ack->flags & link::HelloAck::kPushes) != 0;
    return false;
  };
  {
    Running plain;
    EXPECT_FALSE(acked_pushes(plain.rig));
    push(plain, 1, {20, 0, 0});
    plain.run_for(0.01, {0.05, 0, 0});
    EXPECT_EQ(plain.rig.session.push(), (std::array<double, 3>{}));
    EXPECT_EQ(plain.rig.counters.pushes_refused, 1u);
  }
  BoardOptions o;
  o.client_pushes = true;
  Running r(o);
  EXPECT_TRUE(acked_pushes(r.rig));
  push(r, 1, {20, -5, 3});
  EXPECT_EQ(r.rig.session.push(), (std::array<double, 3>{20, -5, 3}));
  push(r, 1, {-40, 0, 0});  // stale: not above the newest seq
  EXPECT_EQ(r.rig.counters.pushes_stale, 1u);
  EXPECT_EQ(r.rig.session.push()[0], 20);
  // In HOLD too: people push a held robot.
  r.command({0.05, 0, 0}, link::Command::kHold);
  push(r, 2, {30, 0, 0});
  r.run_for(0.04, {0.05, 0, 0}, link::Command::kHold);
  EXPECT_EQ(r.rig.session.state(), link::BoardState::kHold);
  EXPECT_EQ(r.rig.session.push()[0], 30);
  // Pushes stop with their client's: after the hold time without one, none.
  r.run_for(0.02, {0.05, 0, 0}, link::Command::kHold);
  EXPECT_EQ(r.rig.session.push(), (std::array<double, 3>{}));
  EXPECT_EQ(r.rig.counters.pushes_expired, 1u);
  // From anyone else, nothing.
  r.rig.deliver(datagram(1, link::Push{9, 1.0, {50, 0, 0}}, nullptr), Endpoint{0x0A000001, 9});
  EXPECT_EQ(r.rig.session.push(), (std::array<double, 3>{}));
  EXPECT_EQ(r.rig.counters.pushes_taken, 2u);
}

// The rules as properties over random scripts (session_rig.h): strangers, spoofers, garbage and
// replays have no say; HOLD holds; the echo is applied; fresh honest commands are never late; the
// stream goes only to a live client; nothing unauthenticated draws more bytes than it sent.
class SessionProperties : public ::testing::TestWithParam<bool> {};

TEST_P(SessionProperties, HoldOverRandomScripts) {
  const bool keyed = GetParam();
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    std::mt19937_64 rng(seed);
    const auto script = testing::make_script([&] { return rng(); }, 4000);
    const testing::ScriptResult r = testing::play(script, keyed);
    EXPECT_EQ(r.violation, "") << "seed " << seed;
    EXPECT_GT(r.applied, 50u) << "seed " << seed;  // the client drove the board, between stalls
    EXPECT_GT(r.measurements, 400u) << "seed " << seed;
    EXPECT_LE(r.bytes_to_strangers, r.bytes_from_strangers) << "seed " << seed;
  }
}

// The fuzz target's first find with pushes: the client's first command glitched (so nothing is
// applied yet) and its push delivered next must not read as an echo of an unapplied command.
TEST_P(SessionProperties, AFirstCommandGlitchedThenAPushIsNoViolation) {
  std::vector<testing::ScriptEvent> script(500);
  script[0].kind = testing::ScriptEvent::kFutureGlitch;
  EXPECT_EQ(testing::play(script, GetParam()).violation, "");
}

INSTANTIATE_TEST_SUITE_P(KeyedAndNot, SessionProperties, ::testing::Bool(),
                         [](const auto& param_info) { return param_info.param ? "keyed" : "unkeyed"; });

}  // namespace
}  // namespace robian
