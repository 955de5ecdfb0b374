#include "plant/link/board_session.h"

#include <sodium.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace robian {
namespace {
constexpr double kNever = std::numeric_limits<double>::infinity();
constexpr std::size_t kMaxUsedIds = 4096;
}  // namespace

BoardSession::BoardSession(const BoardOptions& options, double step_s,
                           const std::array<std::uint8_t, 16>& cookie_key, BoardIo& io,
                           BoardCounters& counters)
    : options_(options), step_s_(step_s), cookie_key_(cookie_key), io_(io), counters_(counters) {
  used_ids_.reserve(kMaxUsedIds);
  reply_tokens_ = options_.reply_burst;
}

// A keyed hash of the peer's address and its client id (SipHash-2-4 with a key of this board
// run): a peer that echoes it receives our datagrams at that address, and the board keeps no
// state for peers that have not.
std::uint64_t BoardSession::cookie_for(const Endpoint& peer, std::uint32_t client_id) const {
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

link::HelloAck BoardSession::ack_for(std::uint32_t client_id, std::uint64_t cookie, bool open) const {
  link::HelloAck ack;
  ack.client_id = client_id;
  ack.measurement_period_s = open ? publish_every_ * step_s_ : step_s_;
  ack.watchdog_hold_s = options_.watchdog_hold_s;
  ack.watchdog_stop_s = options_.watchdog_stop_s;
  ack.axes = open ? axes_ : link::kAxesXYZ;
  ack.state = state();
  ack.cookie = cookie;
  ack.flags = open ? link::HelloAck::kOpen | (options_.client_pushes ? link::HelloAck::kPushes : 0u) : 0u;
  return ack;
}

// Replies to peers without the session share one token bucket: a flood of hellos costs the
// board at most reply_rate_hz replies a second, each no larger than the hello that drew it.
void BoardSession::reply_to_stranger(const link::Payload& p, const Endpoint& to, double now) {
  reply_tokens_ = std::min(options_.reply_burst,
                           reply_tokens_ + std::max(0.0, now - reply_tokens_time_) * options_.reply_rate_hz);
  reply_tokens_time_ = now;
  if (reply_tokens_ < 1.0) {
    ++counters_.replies_suppressed;
    return;
  }
  reply_tokens_ -= 1.0;
  io_.send(p, to);
}

void BoardSession::refuse(std::uint32_t code, const char* text, const Endpoint& to, double now) {
  link::Error e;
  e.code = code;
  std::strncpy(e.text.data(), text, e.text.size() - 1);
  reply_to_stranger(e, to, now);
}

void BoardSession::handle_hello(const link::Message& m, const link::Hello& hello, const Endpoint& from,
                                double now) {
  const std::uint64_t cookie = cookie_for(from, hello.client_id);
  if (hello.cookie != cookie) {  // not proved (the session's own address included): a challenge
    ++counters_.challenges;
    reply_to_stranger(ack_for(hello.client_id, cookie, false), from, now);
    return;
  }
  // The board's watchdog must not hold between two of the client's commands.
  if (hello.command_period_s >= options_.watchdog_hold_s) {
    refuse(link::Error::kNotGranted, "command period not below the board's hold time", from, now);
    return;
  }
  // One command per tick of the boards.
  if (options_.command_tick_s > 0 &&
      std::abs(hello.command_period_s - options_.command_tick_s) > 1e-6 * options_.command_tick_s) {
    char text[96];  // refuse() keeps what fits an error's 56 bytes
    std::snprintf(text, sizeof text, "command period %g s, boards tick every %g s", hello.command_period_s,
                  options_.command_tick_s);
    refuse(link::Error::kNotGranted, text, from, now);
    return;
  }
  const bool same_session = client_ && *client_ == from && client_id_ == hello.client_id;
  if (same_session) {  // the session's client again: resumes its stream
    if (!replay_.accept(m.counter)) {
      ++counters_.replayed;
      return;
    }
  } else if (session_alive(now) && !(*client_ == from)) {  // one client at a time
    ++counters_.busy;
    refuse(link::Error::kBusy, "busy: another client holds the session", from, now);
    return;
  } else if (std::find(used_ids_.begin(), used_ids_.end(), hello.client_id) != used_ids_.end()) {
    // A client id opens a session once per board run: a replayed hello cannot reset the window.
    // The peer has proved its address, so it is told, and may ask again under a new id.
    ++counters_.replayed;
    refuse(link::Error::kClientIdUsed, "client_id already used: say hello with a new one", from, now);
    return;
  } else {
    // The watchdog first: a board whose last client has been silent past the stop time is
    // stopped before a new session finds it (rule: a session after a silence finds it stopped).
    if (state() != link::BoardState::kStopped && now - last_command_time_ > options_.watchdog_stop_s)
      hold(link::BoardState::kStopped);
    if (used_ids_.size() == kMaxUsedIds) used_ids_.erase(used_ids_.begin());
    used_ids_.push_back(hello.client_id);
    client_ = from;
    client_id_ = hello.client_id;
    replay_.start_at(m.counter);
    last_seq_ = last_applied_ = last_push_seq_ = 0;  // its commands and pushes count from 1
    push_ = {};
    recent_count_ = recent_head_ = 0;
    offset_known_ = false;
    carried_status_ = 0;  // a tick missed in the last session is that session's
    last_command_time_ = now;
    ++counters_.sessions;
  }
  // What the hello asks is granted: its axes, and its measurement period as a whole number of
  // board steps.
  axes_ = hello.axes;
  publish_every_ = std::max(1, static_cast<int>(std::lround(hello.measurement_period_s / step_s_)));
  while (publish_every_ > 1 && publish_every_ * step_s_ > 1.0)
    --publish_every_;  // within what an ack may say
  publish_count_ = 0;
  last_heard_ = now;
  streaming_ = true;
  io_.send(ack_for(hello.client_id, cookie, true), from);
}

// The late rule's reference is the quickest delivery that kLateRun consecutive commands all
// achieved (the largest offset of each run), kept as the minima of two half windows of
// late_reference_s: one command stamped by a glitching clock moves nothing, and a clock that
// drifts, a path that changes or a stall of either end make commands late for a moment, never
// for good.
bool BoardSession::late(double offset, double now) {
  recent_offsets_[recent_head_] = offset;
  recent_head_ = (recent_head_ + 1) % kLateRun;
  recent_count_ = std::min(recent_count_ + 1, kLateRun);
  const double half = options_.late_reference_s / 2;
  if (offset_known_ && now - offset_window_start_ >= half) {
    offset_min_before_ = now - offset_window_start_ >= 2 * half ? kNever : offset_min_now_;
    offset_min_now_ = kNever;
    offset_window_start_ = now;
  }
  if (recent_count_ >= kLateRun) {
    const double run = *std::max_element(recent_offsets_.begin(), recent_offsets_.end());
    if (!offset_known_) {
      offset_min_now_ = offset_min_before_ = run;
      offset_window_start_ = now;
      offset_known_ = true;
    }
    offset_min_now_ = std::min(offset_min_now_, run);
  }
  return offset_known_ && offset - std::min(offset_min_now_, offset_min_before_) > options_.watchdog_hold_s;
}

void BoardSession::hold(link::BoardState state) {
  state_.store(state);
  if (state == link::BoardState::kHold) {
    ++counters_.holds;
    targets_ = io_.mass_positions();  // latched where the masses are
  } else {
    ++counters_.stops;
    targets_ = {};  // safe stop: back to neutral
  }
}

void BoardSession::handle_command(const link::Command& c, double now) {
  if (c.seq <= last_seq_) {  // older than one received: never applied
    ++counters_.commands_stale;
    return;
  }
  if (late(now - c.time_s, now)) {  // delivered too late to be applied
    ++counters_.commands_late;
    return;
  }
  last_seq_ = c.seq;
  last_command_time_ = now;
  if (c.flags & link::Command::kHold) {  // hold where you are; only ARM leaves it
    if (state() == link::BoardState::kRunning) hold(link::BoardState::kHold);
    ++counters_.commands_unapplied;
    return;
  }
  if (state() != link::BoardState::kRunning) {
    if (!(c.flags & link::Command::kArm)) {  // only an explicit re-arm resumes
      ++counters_.commands_unapplied;
      return;
    }
    state_.store(link::BoardState::kRunning);
    ++counters_.rearms;
  }
  for (int i = 0; i < 3; ++i) targets_[i] = axes_ & (1u << i) ? c.target[i] : 0.0;
  last_applied_ = c.seq;
  ++counters_.commands_applied;
}

// Pushes are the world's, not the masses': they apply in HOLD and when stopped, and the late rule
// does not judge them (the newest is the people's force now).
void BoardSession::handle_push(const link::Push& p, double now) {
  if (!options_.client_pushes) {  // the hello_ack said so: nothing to answer
    ++counters_.pushes_refused;
    return;
  }
  if (p.seq <= last_push_seq_) {
    ++counters_.pushes_stale;
    return;
  }
  last_push_seq_ = p.seq;
  push_ = p.force;
  last_push_time_ = now;
  ++counters_.pushes_taken;
}

// The board was not scheduled between two readings of its clock: the watchdog counts only the
// time it was there to hear its client, so its own absence is not taken for the client's
// silence. Every reading goes through here, so a stall is counted once wherever it fell, and no
// stamp moves past now.
void BoardSession::note_clock(double now, double expected) {
  if (!clock_started_) {
    clock_started_ = true;
    last_clock_ = reply_tokens_time_ = now;
    return;
  }
  if (const double away = now - last_clock_ - expected; away > options_.watchdog_hold_s) {
    ++counters_.stalls;
    last_command_time_ = std::min(last_command_time_ + away, now);
    last_heard_ = std::min(last_heard_ + away, now);
    last_push_time_ = std::min(last_push_time_ + away, now);
  }
  last_clock_ = now;
}

void BoardSession::receive(std::span<const std::uint8_t> datagram, const Endpoint& from, double now) {
  ++counters_.received;
  link::Message m;
  const auto result = link::decode(datagram, options_.key ? &*options_.key : nullptr, m);
  if (result == link::DecodeError::kBadTag || result == link::DecodeError::kMissingTag) {
    ++counters_.bad_tag;
    return;
  }
  if (result != link::DecodeError::kOk) {  // an empty datagram included: short
    ++counters_.malformed;
    return;
  }
  if (const auto* hello = std::get_if<link::Hello>(&m.payload)) {
    handle_hello(m, *hello, from, now);
    return;
  }
  if (!client_ || !(*client_ == from)) {
    ++counters_.unexpected_source;
    return;
  }
  // A dormant session resumes only on its client's hello, with the cookie: any other datagram
  // bearing its address (spoofed, without a key) would restart a stream to an unproved peer.
  if (!streaming_) {
    ++counters_.dormant;
    return;
  }
  if (!replay_.accept(m.counter)) {
    ++counters_.replayed;
    return;
  }
  last_heard_ = now;
  if (const auto* c = std::get_if<link::Command>(&m.payload))
    handle_command(*c, now);
  else if (const auto* p = std::get_if<link::Push>(&m.payload))
    handle_push(*p, now);
}

// Commands must keep coming while running; a session whose client is silent ends its stream
// (its last measurement, which says so, still goes).
void BoardSession::step(double now) {
  stream_ends_ = false;
  const bool was_streaming = streaming_;
  const double silent = now - last_command_time_;
  const link::BoardState s = state();
  if (s != link::BoardState::kStopped && silent > options_.watchdog_stop_s)
    hold(link::BoardState::kStopped), streaming_ = false;
  else if (s == link::BoardState::kRunning && silent > options_.watchdog_hold_s)
    hold(link::BoardState::kHold);
  if (streaming_ && now - last_heard_ > options_.watchdog_stop_s) streaming_ = false;
  // A client silent for the hold time pushes no more: its last push must not go on for ever.
  if (push_ != std::array<double, 3>{} && now - last_push_time_ > options_.watchdog_hold_s)
    push_ = {}, ++counters_.pushes_expired;
  if (was_streaming && !streaming_) stream_ends_ = true, ++counters_.streams_ended;
}

void BoardSession::publish(link::Measurement m) {
  if (!client_ || !(streaming_ || stream_ends_)) return;
  // A missed tick is told by the next measurement sent, whatever the measurement period.
  carried_status_ |= m.status & kStatusTickMissed;
  if (!stream_ends_ && publish_count_++ % publish_every_ != 0) return;
  m.status |= carried_status_;
  carried_status_ = 0;
  m.seq = ++measurement_seq_;
  m.last_applied_command = last_applied_;
  m.state = state();
  io_.send(m, *client_);
  ++counters_.measurements_sent;
}

bool BoardSession::command_tick() {
  const std::uint64_t applied = counters_.commands_applied.load(std::memory_order_relaxed);
  const bool running = state() == link::BoardState::kRunning;
  bool fresh = true;
  if (running && ticking_) {
    if (applied == applied_at_tick_) {
      ++counters_.ticks_without_command;
      fresh = false;
    } else if (applied > applied_at_tick_ + 1) {
      counters_.commands_overtaken += applied - applied_at_tick_ - 1;
    }
  }
  ticking_ = running;
  applied_at_tick_ = applied;
  return fresh;
}

}  // namespace robian
