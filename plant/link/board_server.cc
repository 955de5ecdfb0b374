#include "plant/link/board_server.h"

#include <sodium.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "engine/base/monotonic_clock.h"

namespace robian {
namespace {
constexpr double kNever = std::numeric_limits<double>::infinity();
}

BoardServer::BoardServer(const TorsoConfig& torso, const BoardOptions& options)
    : torso_config_(torso),
      options_(options),
      torso_(torso),
      socket_(options.bind),
      pushes_(options.pushes ? PushSchedule(*options.pushes) : PushSchedule()) {
  if (sodium_init() < 0) throw std::runtime_error("robian-board: libsodium cannot be initialised");
  // Room for a few tens of milliseconds of a 200 000 a second flood, so that a board thread the
  // system did not schedule for a moment still finds its client's commands among it.
  socket_.set_receive_buffer(4 << 20);
  randombytes_buf(cookie_key_.data(), cookie_key_.size());
}

std::string BoardServer::summary() const {
  std::string text;
  counters_.for_each([&](const char* name, const std::atomic<std::uint64_t>& value) {
    if (!text.empty()) text += ", ";
    text += std::to_string(value.load()) + " " + name;
  });
  return text;
}

// A keyed hash of the peer's address and its client id (SipHash-2-4 with a key of this board
// run): a peer that echoes it receives our datagrams at that address, and the board keeps no
// state for peers that have not.
std::uint64_t BoardServer::cookie_for(const Endpoint& peer, std::uint32_t client_id) const {
  std::uint8_t in[10];
  for (int i = 0; i < 4; ++i) in[i] = static_cast<std::uint8_t>(peer.address >> (8 * i));
  in[4] = static_cast<std::uint8_t>(peer.port), in[5] = static_cast<std::uint8_t>(peer.port >> 8);
  for (int i = 0; i < 4; ++i) in[6 + i] = static_cast<std::uint8_t>(client_id >> (8 * i));
  std::uint8_t out[crypto_shorthash_BYTES];
  crypto_shorthash(out, in, sizeof in, cookie_key_.data());
  std::uint64_t cookie = 0;
  for (int i = 0; i < 8; ++i) cookie |= std::uint64_t{out[i]} << (8 * i);
  return cookie == 0 ? 1 : cookie;
}

link::HelloAck BoardServer::ack_for(std::uint32_t client_id, std::uint64_t cookie, bool open) const {
  link::HelloAck ack;
  ack.client_id = client_id;
  ack.measurement_period_s = torso_config_.step_s;
  ack.watchdog_hold_s = options_.watchdog_hold_s;
  ack.watchdog_stop_s = options_.watchdog_stop_s;
  ack.state = state_.load();
  ack.cookie = cookie;
  ack.flags = open ? link::HelloAck::kOpen : 0;
  return ack;
}

void BoardServer::send(const link::Payload& p, const Endpoint& to) {
  std::uint8_t buffer[link::kMaxDatagram];
  const std::size_t n =
      link::encode(link::Message{++counter_, p}, options_.key ? &*options_.key : nullptr, buffer);
  socket_.send_to(to, {buffer, n});
}

// Replies to peers without the session share one token bucket: a flood of hellos costs the
// board at most reply_rate_hz replies a second, each no larger than the hello that drew it.
void BoardServer::reply_to_stranger(const link::Payload& p, const Endpoint& to, double now) {
  reply_tokens_ =
      std::min(options_.reply_burst, reply_tokens_ + (now - reply_tokens_time_) * options_.reply_rate_hz);
  reply_tokens_time_ = now;
  if (reply_tokens_ < 1.0) {
    ++counters_.replies_suppressed;
    return;
  }
  reply_tokens_ -= 1.0;
  send(p, to);
}

void BoardServer::handle_hello(const link::Message& m, const link::Hello& hello, const Endpoint& from,
                               double now) {
  if (client_ && *client_ == from && client_id_ == hello.client_id) {  // the session's client again
    if (!replay_.accept(m.counter)) {
      ++counters_.replayed;
      return;
    }
    last_heard_ = now;
    streaming_ = true;
    send(ack_for(hello.client_id, cookie_for(from, hello.client_id), true), from);
    return;
  }
  const std::uint64_t cookie = cookie_for(from, hello.client_id);
  if (hello.cookie != cookie) {  // not proved yet: a challenge, and nothing kept
    ++counters_.challenges;
    reply_to_stranger(ack_for(hello.client_id, cookie, false), from, now);
    return;
  }
  if (session_alive(now) && !(*client_ == from)) {  // one client at a time
    ++counters_.busy;
    link::Error e;
    e.code = link::Error::kBusy;
    std::strncpy(e.text.data(), "busy: another client holds the session", e.text.size() - 1);
    reply_to_stranger(e, from, now);
    return;
  }
  // A client id opens a session once per board run: a replayed hello cannot reset the window.
  // The peer has proved its address, so it is told, and may ask again under a new id.
  if (std::find(used_ids_.begin(), used_ids_.end(), hello.client_id) != used_ids_.end()) {
    ++counters_.replayed;
    link::Error e;
    e.code = link::Error::kClientIdUsed;
    std::strncpy(e.text.data(), "client_id already used: say hello with a new one", e.text.size() - 1);
    reply_to_stranger(e, from, now);
    return;
  }
  if (used_ids_.size() == 4096) used_ids_.erase(used_ids_.begin());
  used_ids_.push_back(hello.client_id);
  client_ = from;
  client_id_ = hello.client_id;
  replay_.reset();
  (void)replay_.accept(m.counter);
  last_applied_ = 0;  // its commands count from 1
  offset_known_ = false;
  last_heard_ = last_command_time_ = now;
  streaming_ = true;
  ++counters_.sessions;
  send(ack_for(hello.client_id, cookie, true), from);
}

// The late rule's reference is the quickest delivery of the last late_reference_s, kept as the
// minima of two half windows: it follows clocks that drift and paths that change, and a stall of
// either end shows as commands late for a moment, never for good.
bool BoardServer::late(double offset, double now) {
  const double half = options_.late_reference_s / 2;
  if (!offset_known_) {
    offset_min_now_ = offset_min_before_ = offset;
    offset_window_start_ = now;
    offset_known_ = true;
  }
  if (now - offset_window_start_ >= half) {
    offset_min_before_ = now - offset_window_start_ >= 2 * half ? kNever : offset_min_now_;
    offset_min_now_ = kNever;
    offset_window_start_ = now;
  }
  offset_min_now_ = std::min(offset_min_now_, offset);
  return offset - std::min(offset_min_now_, offset_min_before_) > options_.watchdog_hold_s;
}

void BoardServer::handle_command(const link::Command& c, double now) {
  if (c.seq <= last_applied_) {  // older than what is applied: never applied
    ++counters_.commands_stale;
    return;
  }
  if (late(now - c.time_s, now)) {  // delivered too late to be applied
    ++counters_.commands_late;
    return;
  }
  last_applied_ = c.seq;
  last_command_time_ = now;
  const link::BoardState state = state_.load();
  if (state != link::BoardState::kRunning) {
    if (!(c.flags & link::Command::kArm)) return;  // only an explicit re-arm resumes
    state_.store(link::BoardState::kRunning);
    ++counters_.rearms;
  }
  if (c.flags & link::Command::kHold) return;
  targets_.target = c.target;
  ++counters_.commands_applied;
}

// Each datagram is timed when it is read, not at the step's start: the board may be stopped
// between the two (a loaded machine, SIGSTOP), and a command sent meanwhile would then look
// quicker than any real delivery and make every fresh command late for late_reference_s.
// The board was not scheduled between two readings of its clock (a loaded machine, a debugger):
// the watchdog counts only the time it was there to hear its client, so its own absence is not
// taken for the client's silence. Every reading goes through here, the step's and each
// datagram's, so a stall is counted once, wherever it fell; and no stamp moves past now.
void BoardServer::note_clock(double now, double expected) {
  if (const double away = now - last_clock_ - expected; away > options_.watchdog_hold_s) {
    ++counters_.stalls;
    last_command_time_ = std::min(last_command_time_ + away, now);
    last_heard_ = std::min(last_heard_ + away, now);
  }
  last_clock_ = now;
}

void BoardServer::receive_all() {
  std::uint8_t buffer[link::kMaxDatagram + 1];
  Endpoint from;
  for (int i = 0; i < options_.receive_budget; ++i) {
    const std::size_t n = socket_.receive({buffer, sizeof buffer}, from, 0);
    if (n == 0) return;
    const double now = monotonic_s();
    note_clock(now, 0.0);
    ++counters_.received;
    link::Message m;
    const auto result =
        link::decode({buffer, std::min(n, sizeof buffer)}, options_.key ? &*options_.key : nullptr, m);
    if (result == link::DecodeError::kBadTag || result == link::DecodeError::kMissingTag) {
      ++counters_.bad_tag;
      continue;
    }
    if (result != link::DecodeError::kOk) {
      ++counters_.malformed;
      continue;
    }
    if (const auto* hello = std::get_if<link::Hello>(&m.payload)) {
      handle_hello(m, *hello, from, now);
      continue;
    }
    if (!client_ || !(*client_ == from)) {
      ++counters_.unexpected_source;
      continue;
    }
    if (!replay_.accept(m.counter)) {
      ++counters_.replayed;
      continue;
    }
    last_heard_ = now;
    streaming_ = true;
    if (const auto* c = std::get_if<link::Command>(&m.payload)) handle_command(*c, now);
  }
  ++counters_.receive_budget_hits;  // the rest waits for the next step
}

// Commands must keep coming while running; a session whose client is silent ends its stream.
// Returns true when the stream ends at this step (its last measurement, which says so, still goes).
bool BoardServer::watchdog(double now) {
  const bool was_streaming = streaming_;
  const double silent = now - last_command_time_;
  const link::BoardState state = state_.load();
  if (state != link::BoardState::kStopped && silent > options_.watchdog_stop_s) {
    state_.store(link::BoardState::kStopped);
    ++counters_.stops;
    if (streaming_) streaming_ = false, ++counters_.streams_ended;
  } else if (state == link::BoardState::kRunning && silent > options_.watchdog_hold_s) {
    state_.store(link::BoardState::kHold);
    ++counters_.holds;
    targets_.target = torso_.mass_positions();  // latched where the masses are
  }
  if (streaming_ && now - last_heard_ > options_.watchdog_stop_s)
    streaming_ = false, ++counters_.streams_ended;
  if (state_.load() == link::BoardState::kStopped) targets_ = Command{};  // safe stop: back to neutral
  return was_streaming && !streaming_;
}

void BoardServer::run(const std::atomic<bool>& stop) {
  const double period = torso_config_.step_s;
  double base = monotonic_s();
  last_clock_ = base;
  reply_tokens_ = options_.reply_burst, reply_tokens_time_ = base;
  for (std::uint64_t k = 0; !stop.load(std::memory_order_relaxed); ++k) {
    const double due = base + static_cast<double>(k) * period;
    sleep_until(due);
    const double now = monotonic_s();
    note_clock(now, period);
    // The torso catches up after a stall, step by step; beyond the stop time it resumes from now
    // instead, as the robot's world would have gone on without its board.
    if (now - due > options_.watchdog_stop_s) base += now - due;
    receive_all();
    const bool stream_ends = watchdog(now);
    const double t = torso_.measure().time;
    torso_.set_external_force({ExternalForce::Body::kTrunk, pushes_.force_at(t)});
    torso_.advance(targets_);
    if (client_ && (streaming_ || stream_ends)) {
      const Measurement& m = torso_.measure();
      link::Measurement out;
      out.seq = ++measurement_seq_;
      out.last_applied_command = last_applied_;
      out.board_time_s = m.time;
      out.force = m.wrench.force;
      out.moment = m.wrench.moment;
      out.encoder = m.encoder;
      out.status = m.status;
      out.state = state_.load();
      send(out, *client_);
      ++counters_.measurements_sent;
    }
  }
}

}  // namespace robian
