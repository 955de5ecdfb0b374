// A board session on a made-up clock, for checking its rules as properties (docs/link-protocol.md,
// "Rules"): the board's steps, an honest client that behaves as LinkPlant does, and a script of
// what everyone else sends (strangers, a spoofer of the client's address, garbage, empty
// datagrams, replays; commands and pushes), with the client's own clock glitches and stalls of either end.
//
// A script plays into two rigs at once: one with everything, one without the datagrams that must
// have no say. The board must behave the same towards the client in both (the differential
// property), and the rig with everything must keep the direct invariants at every step.
// board_session_test runs scripts drawn at random; board_session_fuzz lets libFuzzer write them.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "plant/link/board_session.h"
#include "plant/link/link_protocol.h"

namespace robian::testing {

inline constexpr Endpoint kClientAddress{0x7F000001, 40000};
inline constexpr double kStep = 0.001;

inline std::vector<std::uint8_t> datagram(std::uint64_t counter, const link::Payload& p,
                                          const link::Key* key) {
  std::vector<std::uint8_t> out(link::kMaxDatagram);
  out.resize(link::encode(link::Message{counter, p}, key, out));
  return out;
}

class SessionRig : public BoardIo {
 public:
  struct Sent {
    Endpoint to;
    std::size_t bytes;
    link::Message message;
  };

  SessionRig(const BoardOptions& o, const std::array<std::uint8_t, 16>& cookie_key)
      : options(o), session(o, kStep, cookie_key, *this, counters) {}

  void send(const link::Payload& p, const Endpoint& to) override {
    const auto bytes = datagram(++counter_, p, options.key ? &*options.key : nullptr);
    Sent s{to, bytes.size(), {}};
    (void)link::decode(bytes, options.key ? &*options.key : nullptr, s.message);
    sent.push_back(s);
  }
  std::array<double, 3> mass_positions() const override { return masses; }

  // One board step: its clock, the watchdog, the masses towards their targets (at most 0.1 m/s,
  // like position loops), and the step's measurement.
  void step() {
    session.note_clock(now, kStep);
    session.step(now);
    for (int i = 0; i < 3; ++i) masses[i] += std::clamp(session.targets()[i] - masses[i], -1e-4, 1e-4);
    link::Measurement m;
    m.board_time_s = now;
    m.encoder = masses;
    session.publish(m);
    now += kStep;
  }
  void deliver(std::span<const std::uint8_t> bytes, const Endpoint& from) {
    session.receive(bytes, from, now);
  }

  BoardOptions options;
  BoardCounters counters;
  BoardSession session;
  double now = 1000.0;
  std::array<double, 3> masses{};
  std::vector<Sent> sent;

 private:
  std::uint64_t counter_ = 0;
};

// The client as LinkPlant behaves: a command every 10 ms, ARM while the board it last heard of
// is not running, its hello with the cookie again when no measurement came for 30 ms.
struct HonestClient {
  std::uint32_t id = 77;
  double measurement_period_s = 0.001;  // what its hello asks for
  std::uint64_t counter = 0, seq = 0, cookie = 0;
  const link::Key* key = nullptr;
  link::BoardState seen = link::BoardState::kStopped;
  double last_measurement = 0.0, last_hello = -1.0;
  std::size_t read = 0;  // how much of the rig's `sent` it has read
  bool open = false;
  std::map<std::uint64_t, std::array<double, 3>> targets;  // what each command asked

  std::vector<std::uint8_t> hello() {
    link::Hello h;
    h.client_id = id;
    h.cookie = cookie;
    h.measurement_period_s = measurement_period_s;
    return datagram(++counter, h, key);
  }
  std::vector<std::uint8_t> command(double time_s, const std::array<double, 3>& target, bool hold = false) {
    link::Command c;
    c.seq = ++seq;
    c.time_s = time_s;
    c.target = target;
    c.flags = hold ? link::Command::kHold : seen != link::BoardState::kRunning ? link::Command::kArm : 0;
    targets[c.seq] = target;
    return datagram(++counter, c, key);
  }
  std::uint64_t push_seq = 0;
  std::vector<std::uint8_t> push(double time_s, const std::array<double, 3>& force) {
    return datagram(++counter, link::Push{++push_seq, time_s, force}, key);
  }
  void read_replies(SessionRig& rig) {
    for (; read < rig.sent.size(); ++read) {
      const SessionRig::Sent& s = rig.sent[read];
      if (!(s.to == kClientAddress)) continue;
      if (const auto* ack = std::get_if<link::HelloAck>(&s.message.payload)) {
        cookie = ack->cookie;
        if (ack->flags & link::HelloAck::kOpen) open = true, last_measurement = rig.now;
      } else if (const auto* m = std::get_if<link::Measurement>(&s.message.payload)) {
        seen = m->state;
        last_measurement = rig.now;
      }
    }
  }
};

// One step of a script: what happens during that board millisecond.
struct ScriptEvent {
  enum Kind : std::uint8_t {
    kNothing,
    kStrangerHello,    // cookie 0 or made up, from a stranger's address
    kStrangerCommand,  // a well-formed command from a stranger (untagged or with its own key)
    kGarbage,          // random bytes, any size, from anyone
    kEmpty,            // an empty datagram (from the client's address or a stranger's)
    kSpoof,            // from the client's address: with a key, a forged tag; without, while dormant
    kReplay,           // one of the client's own earlier datagrams again
    kFutureGlitch,     // the client's clock, for one command, 1000 s ahead (it has a say)
    kPastGlitch,       // ... or 5 s behind
    kBoardStall,       // the board is not scheduled for `length` ms
    kClientStall,      // the client is not scheduled for `length` ms
    kClientHold,       // the client's command asks the board to hold (it re-arms later)
  } kind = kNothing;
  std::uint32_t length = 0;  // ms, or bytes
  std::uint64_t value = 0;   // a cookie, a counter, a stranger's port...
  std::vector<std::uint8_t> bytes;
  // What must have no say on the board's behaviour towards the client.
  bool no_say() const { return kind >= kStrangerHello && kind <= kReplay; }
};

struct ScriptResult {
  std::string violation;  // empty: every invariant held
  std::uint64_t applied = 0, late = 0, holds = 0, measurements = 0, bytes_to_strangers = 0,
                bytes_from_strangers = 0;
};

// Plays `script` into both rigs; the first broken invariant ends it.
inline ScriptResult play(const std::vector<ScriptEvent>& script, bool keyed) {
  BoardOptions o;
  link::Key key;
  key.bytes.fill(0x5A);
  if (keyed) o.key = key;
  o.client_pushes = true;  // the client's pushes are part of what it has a say in
  std::array<std::uint8_t, 16> cookie_key{};
  cookie_key.fill(0x11);
  SessionRig all(o, cookie_key), quiet(o, cookie_key);
  HonestClient ca, cq;
  ca.key = cq.key = keyed ? &key : nullptr;
  ScriptResult r;
  const double clock_offset = -900.0;  // the client's clock is not the board's
  const auto fail = [&](const std::string& what) {
    if (r.violation.empty()) r.violation = what + " at board time " + std::to_string(all.now - 1000.0) + " s";
  };

  // Opening, as a client does it: cookie 0, the challenge, the hello with its cookie.
  for (auto p : {std::pair{&all, &ca}, std::pair{&quiet, &cq}}) {
    auto& [rig, client] = p;
    for (int i = 0; i < 2 && !client->open; ++i) {
      rig->deliver(client->hello(), kClientAddress);
      client->read_replies(*rig);
    }
  }
  if (!ca.open || !cq.open) return {"the honest client could not open its session"};

  struct Pending {
    double at, sent;
    std::vector<std::uint8_t> bytes;
    std::uint64_t seq;          // 0: not a command the board must apply at once
    std::uint64_t command = 0;  // its seq if a command
    bool hold = false;
  };
  std::deque<Pending> in_flight_a, in_flight_q;
  std::vector<std::vector<std::uint8_t>> history;  // the client's delivered datagrams, for replays
  std::map<std::uint32_t, std::uint64_t> from_stranger, to_stranger;
  double board_stall_until = 0, client_stall_until = 0, last_command = -1;
  double client_heard = all.now;                   // last time a datagram of the client's reached the board
  double board_absent = 0, absent_when_heard = 0;  // board stall time, in all and until then
  std::array<double, 3> hold_latch{};
  link::BoardState previous_state = all.session.state();
  std::size_t compared = 0;

  for (const ScriptEvent& e : script) {
    const double now = all.now;
    const bool board_runs = now >= board_stall_until, client_runs = now >= client_stall_until;
    // The client: reads, then says hello or commands.
    if (client_runs) {
      ca.read_replies(all), cq.read_replies(quiet);
      if (now - ca.last_measurement > 0.030 && now - ca.last_hello >= 0.1) {
        for (auto p : {std::pair{&ca, &in_flight_a}, std::pair{&cq, &in_flight_q}})
          p.second->push_back({now + 0.0005, now, p.first->hello(), 0});
        ca.last_hello = now;
      }
      if (now - last_command >= 0.010 - 1e-9) {
        const std::array<double, 3> target{0.05 * std::sin(3 * now), 0.03 * std::cos(2 * now), 0.02};
        double time_s = now + clock_offset;
        if (e.kind == ScriptEvent::kFutureGlitch) time_s += 1000.0;
        if (e.kind == ScriptEvent::kPastGlitch) time_s -= 5.0;
        const double delay = 0.0005 + 0.0015 * static_cast<double>(e.value % 8) / 8.0;
        const bool hold = e.kind == ScriptEvent::kClientHold;
        in_flight_a.push_back({now + delay, now, ca.command(time_s, target, hold), ca.seq});
        in_flight_q.push_back({now + delay, now, cq.command(time_s, target, hold), cq.seq});
        in_flight_a.back().command = ca.seq, in_flight_a.back().hold = hold;
        if (e.kind == ScriptEvent::kFutureGlitch || e.kind == ScriptEvent::kPastGlitch || hold)
          in_flight_a.back().seq = 0;  // not a command the board must apply
        // The experiment's push, with each command.
        const std::array<double, 3> force{20 * std::sin(now), 0.0, 10 * std::cos(5 * now)};
        in_flight_a.push_back({now + delay, now, ca.push(time_s, force), 0});
        in_flight_q.push_back({now + delay, now, cq.push(time_s, force), 0});
        last_command = now;
      }
    }
    if (e.kind == ScriptEvent::kBoardStall) board_stall_until = now + e.length * 1e-3;
    if (e.kind == ScriptEvent::kClientStall) client_stall_until = now + e.length * 1e-3;

    if (board_runs) {
      // What no one should heed, into `all` only.
      const Endpoint stranger{0x0A000000u | static_cast<std::uint32_t>(e.value & 0xFFFF),
                              static_cast<std::uint16_t>(1 + (e.value >> 16) % 65535)};
      const auto from_outside = [&](const std::vector<std::uint8_t>& bytes, const Endpoint& from) {
        all.deliver(bytes, from);
        if (!(from == kClientAddress)) from_stranger[from.address] += bytes.size();
      };
      switch (e.kind) {
        case ScriptEvent::kStrangerHello: {
          link::Hello h;
          h.client_id = static_cast<std::uint32_t>(e.value) | 1;
          h.cookie = e.length % 2 ? e.value : 0;
          from_outside(datagram(1 + e.value % 1000, h, keyed ? &key : nullptr), stranger);
          break;
        }
        case ScriptEvent::kStrangerCommand: {
          link::Command c;
          c.seq = 1 + e.value % 100000;
          c.time_s = 100.0;
          c.target = {0.5, -0.5, 0.5};
          const link::Push push{1 + e.value % 100000, 100.0, {300, -300, 300}};
          const link::Payload p = (e.length / 8) % 2 ? link::Payload{push} : link::Payload{c};
          link::Key theirs;
          theirs.bytes.fill(0x77);
          from_outside(datagram(1 + e.value, p, e.length % 2 ? &theirs : nullptr), stranger);
          break;
        }
        case ScriptEvent::kGarbage:  // (a fuzzer could forge a valid datagram: without a key, not as the
                                     // client)
          from_outside(e.bytes, keyed && e.length % 3 == 0 ? kClientAddress : stranger);
          break;
        case ScriptEvent::kEmpty:
          from_outside({}, e.length % 2 ? kClientAddress : stranger);
          break;
        case ScriptEvent::kSpoof: {
          link::Command c;
          c.seq = ca.seq + 1 + e.value % 1000;
          c.time_s = now + clock_offset;
          c.target = {-0.6, 0.6, -0.6};
          c.flags = link::Command::kArm;
          link::Heartbeat hb;
          hb.seq = 1;
          hb.time_s = 1.0;
          const link::Push push{ca.push_seq + 1 + e.value % 1000, now + clock_offset, {-300, 300, -300}};
          const link::Payload p = (e.length / 8) % 2 ? link::Payload{push}
                                  : e.length % 2     ? link::Payload{c}
                                                     : link::Payload{hb};
          if (keyed) {
            link::Key forged;
            forged.bytes.fill(0x42);
            from_outside(datagram(ca.counter + 1 + e.value % 50, p, e.length % 4 < 2 ? &forged : nullptr),
                         kClientAddress);
          } else if (!all.session.streaming()) {  // without a key, only a dormant session is safe
            from_outside(datagram(ca.counter + 1 + e.value % 50, p, nullptr), kClientAddress);
          }
          break;
        }
        case ScriptEvent::kReplay:
          if (!history.empty()) from_outside(history[e.value % history.size()], kClientAddress);
          break;
        default:
          break;
      }
      // The client's datagrams that have arrived, into both.
      for (auto p : {std::pair{&all, &in_flight_a}, std::pair{&quiet, &in_flight_q}}) {
        auto& [rig, queue] = p;
        while (!queue->empty() && queue->front().at <= now) {
          const Pending d = queue->front();
          queue->pop_front();
          const bool running = rig->session.state() == link::BoardState::kRunning;
          const bool live = rig->session.streaming();
          const std::uint64_t counted = rig->counters.commands_late + rig->counters.commands_stale;
          rig->deliver(d.bytes, kClientAddress);
          if (rig == &all) {
            history.push_back(d.bytes);  // what a replay may copy: what was on the wire
            if (rig->session.streaming()) client_heard = now, absent_when_heard = board_absent;
            // A fresh command (delivered within 5 ms) to a live session is applied at once when
            // the board runs or it re-arms; never late, never stale.
            // The echo means applied: a command the board now echoes is followed.
            const auto echoed = ca.targets.find(rig->session.last_applied());
            if (d.command != 0 && rig->session.last_applied() == d.command &&
                (rig->session.state() != link::BoardState::kRunning || echoed == ca.targets.end() ||
                 echoed->second != rig->session.targets()))
              fail("the board echoes a command it does not follow");
            // HOLD means hold: the client's HOLD to a running board holds it.
            if (d.hold && running && rig->counters.commands_late + rig->counters.commands_stale == counted &&
                rig->session.state() != link::BoardState::kHold)
              fail("a HOLD command did not hold the board");
            const bool fresh = d.seq != 0 && now - d.sent <= 0.005;
            if (fresh && live && (rig->counters.commands_late + rig->counters.commands_stale != counted))
              fail("a fresh honest command was refused as late or stale");
            if (fresh && live && running && rig->session.last_applied() != d.seq)
              fail("a fresh honest command to a running board was not applied");
          }
        }
      }
      all.step(), quiet.step();
    } else {
      all.now += kStep, quiet.now += kStep;
      board_absent += kStep;
    }

    // Direct invariants, on the rig with everything.
    const link::BoardState s = all.session.state();
    if (s == link::BoardState::kHold && previous_state != link::BoardState::kHold) hold_latch = all.masses;
    if (s == link::BoardState::kHold) {
      for (int i = 0; i < 3; ++i)
        if (std::abs(all.session.targets()[i] - hold_latch[i]) > 1e-12 ||
            std::abs(all.masses[i] - hold_latch[i]) > 1e-12)
          fail("HOLD did not hold the masses where they were");
    }
    previous_state = s;
    if (s == link::BoardState::kRunning && all.session.last_applied() != 0) {
      const auto it = ca.targets.find(all.session.last_applied());
      if (it == ca.targets.end() || it->second != all.session.targets())
        fail("the echo names a command whose targets are not followed");
    }
    for (; compared < all.sent.size(); ++compared) {
      const SessionRig::Sent& sent = all.sent[compared];
      if (!(sent.to == kClientAddress)) {
        to_stranger[sent.to.address] += sent.bytes;
        continue;
      }
      if (std::holds_alternative<link::Measurement>(sent.message.payload)) {
        ++r.measurements;
        if (all.now - client_heard - (board_absent - absent_when_heard) > o.watchdog_stop_s + 2 * kStep)
          fail("a measurement went to a client not heard for longer than the stop time");
      }
    }
    for (const auto& [address, bytes] : to_stranger)
      if (bytes > from_stranger[address]) fail("a stranger drew more bytes than it sent");
    // The differential property: the board's behaviour towards the client is the same with and
    // without what must have no say.
    if (all.session.state() != quiet.session.state() || all.session.targets() != quiet.session.targets() ||
        all.session.last_applied() != quiet.session.last_applied() ||
        all.session.streaming() != quiet.session.streaming() || all.session.push() != quiet.session.push())
      fail("datagrams that must have no say changed the session (state " +
           std::to_string(static_cast<int>(all.session.state())) + " vs " +
           std::to_string(static_cast<int>(quiet.session.state())) + ", echo " +
           std::to_string(all.session.last_applied()) + " vs " +
           std::to_string(quiet.session.last_applied()) + ", streaming " +
           std::to_string(all.session.streaming()) + " vs " + std::to_string(quiet.session.streaming()) +
           "; last event " + std::to_string(e.kind) + ")");
    if (!r.violation.empty()) break;
  }
  r.applied = all.counters.commands_applied, r.late = all.counters.commands_late,
  r.holds = all.counters.holds;
  for (const auto& [address, bytes] : to_stranger) r.bytes_to_strangers += bytes;
  for (const auto& [address, bytes] : from_stranger) r.bytes_from_strangers += bytes;
  return r;
}

// A script of `steps` board milliseconds drawn from `next()` (a random generator): about one
// datagram of a stranger, a spoofer or garbage every 7 ms, a glitch of the client's clock every
// second or so, a stall of the board or of the client (20-720 ms) about once a second each.
inline std::vector<ScriptEvent> make_script(const std::function<std::uint64_t()>& next, std::size_t steps) {
  std::vector<ScriptEvent> script(steps);
  for (ScriptEvent& e : script) {
    const std::uint64_t c = next();
    e.value = next();
    e.length = static_cast<std::uint32_t>(c >> 16);
    const auto kind = c % 64;
    if (kind >= ScriptEvent::kStrangerHello && kind <= ScriptEvent::kPastGlitch)
      e.kind = static_cast<ScriptEvent::Kind>(kind);
    else if (kind == 9 && (c >> 6) % 16 == 0)
      e.kind = ScriptEvent::kBoardStall, e.length = 20 + e.length % 700;
    else if (kind == 10 && (c >> 6) % 16 == 0)
      e.kind = ScriptEvent::kClientStall, e.length = 20 + e.length % 700;
    else if (kind == 11)
      e.kind = ScriptEvent::kClientHold;
    if (e.kind == ScriptEvent::kGarbage) {
      e.bytes.resize(e.length % 200);
      for (auto& b : e.bytes) b = static_cast<std::uint8_t>(next());
    }
  }
  return script;
}

}  // namespace robian::testing
