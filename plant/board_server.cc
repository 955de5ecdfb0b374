#include "plant/board_server.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "engine/monotonic_clock.h"

namespace robian {

BoardServer::BoardServer(const TorsoConfig& torso, const BoardOptions& options)
    : torso_config_(torso),
      options_(options),
      torso_(torso),
      socket_(options.bind),
      pushes_(options.pushes ? PushSchedule(*options.pushes) : PushSchedule()) {}

// A hello from `from` may open the session: none yet, the same client, or the last one ended in
// a safe stop.
bool BoardServer::may_take(const Endpoint& from) const {
  return !client_ || *client_ == from || state_.load() == link::BoardState::kStopped;
}

void BoardServer::send(const link::Payload& p, const Endpoint& to) {
  std::uint8_t buffer[link::kMaxDatagram];
  const std::size_t n =
      link::encode(link::Message{++counter_, p}, options_.key ? &*options_.key : nullptr, buffer);
  socket_.send_to(to, {buffer, n});
}

void BoardServer::handle(const link::Message& m, const Endpoint& from, double now) {
  if (const auto* hello = std::get_if<link::Hello>(&m.payload)) {
    if (!may_take(from)) {  // one client at a time
      link::Error e;
      e.code = 1;
      std::strncpy(e.text.data(), "busy: another client holds the session", e.text.size() - 1);
      send(e, from);
      return;
    }
    if (!(client_ && *client_ == from && client_id_ == hello->client_id)) {  // a new session
      offset_known_ = false;
      last_applied_ = 0;  // its commands count from 1
    }
    client_ = from;
    client_id_ = hello->client_id;
    link::HelloAck ack;
    ack.client_id = hello->client_id;
    ack.measurement_period_s = torso_config_.step_s;
    ack.watchdog_hold_s = options_.watchdog_hold_s;
    ack.watchdog_stop_s = options_.watchdog_stop_s;
    ack.state = state_.load();
    send(ack, from);
    return;
  }
  if (!client_ || !(*client_ == from)) {
    ++counters_.unexpected_source;
    return;
  }
  if (const auto* c = std::get_if<link::Command>(&m.payload)) {
    if (c->seq <= last_applied_) {  // older than what is applied: never applied
      ++counters_.commands_stale;
      return;
    }
    const double offset = now - c->time_s;
    if (!offset_known_ || offset < offset_) offset_ = offset, offset_known_ = true;
    if (offset - offset_ > options_.watchdog_hold_s) {  // delivered too late to be applied
      ++counters_.commands_late;
      return;
    }
    last_applied_ = c->seq;
    last_command_time_ = now;
    const link::BoardState state = state_.load();
    if (state != link::BoardState::kRunning) {
      if (!(c->flags & link::Command::kArm)) return;  // only an explicit re-arm resumes
      state_.store(link::BoardState::kRunning);
      ++counters_.rearms;
    }
    if (c->flags & link::Command::kHold) return;
    targets_.target = c->target;
    ++counters_.commands_applied;
  }
}

void BoardServer::receive_all(double now) {
  std::uint8_t buffer[link::kMaxDatagram + 1];
  Endpoint from;
  for (;;) {
    const std::size_t n = socket_.receive({buffer, sizeof buffer}, from, 0);
    if (n == 0) return;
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
    // The replay window follows the session's client. A hello with a client_id this board has
    // never seen, from a sender that may take the session, starts a new session and resets the
    // window; a replayed hello (an id already used) is judged by the window like any message,
    // so it cannot reopen an old session's counters. Anything else from another sender is
    // answered (a hello: busy) or dropped, without touching the window.
    const auto* hello = std::get_if<link::Hello>(&m.payload);
    if (hello && may_take(from) &&
        std::find(used_ids_.begin(), used_ids_.end(), hello->client_id) == used_ids_.end()) {
      if (used_ids_.size() == 4096) used_ids_.erase(used_ids_.begin());
      used_ids_.push_back(hello->client_id);
      replay_.reset();
      client_.reset();
    }
    const bool from_client = client_ && *client_ == from;
    if (from_client || !client_) {
      if (!replay_.accept(m.counter)) {
        ++counters_.replayed;
        continue;
      }
    }
    handle(m, from, now);
  }
}

void BoardServer::run(const std::atomic<bool>& stop) {
  const double period = torso_config_.step_s, t0 = monotonic_s();
  for (std::uint64_t k = 0; !stop.load(std::memory_order_relaxed); ++k) {
    sleep_until(t0 + static_cast<double>(k) * period);
    const double now = torso_.measure().time;
    receive_all(now);
    // The watchdog: commands must keep coming while running.
    const link::BoardState state = state_.load();
    if (state == link::BoardState::kRunning && now - last_command_time_ > options_.watchdog_stop_s) {
      state_.store(link::BoardState::kStopped);
      ++counters_.stops;
    } else if (state == link::BoardState::kRunning && now - last_command_time_ > options_.watchdog_hold_s) {
      state_.store(link::BoardState::kHold);
      ++counters_.holds;
      targets_.target = torso_.mass_positions();  // latched where the masses are
    } else if (state == link::BoardState::kHold && now - last_command_time_ > options_.watchdog_stop_s) {
      state_.store(link::BoardState::kStopped);
      ++counters_.stops;
    }
    if (state_.load() == link::BoardState::kStopped) targets_ = Command{};  // safe stop: back to neutral
    torso_.set_external_force({ExternalForce::Body::kTrunk, pushes_.force_at(now)});
    torso_.advance(targets_);
    if (client_) {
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
