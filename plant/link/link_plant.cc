#include "plant/link/link_plant.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "base/enum_names.h"
#include "base/monotonic_clock.h"

namespace robian {

constexpr EnumNames<LinkState, 4> kLinkStates{"link state",
                                              {{{LinkState::kConnecting, "connecting"},
                                                {LinkState::kConnected, "connected"},
                                                {LinkState::kDegraded, "degraded"},
                                                {LinkState::kLost, "lost"}}}};
std::string_view to_string(LinkState s) { return kLinkStates.name(s); }

constexpr EnumNames<RearmPolicy, 3> kRearmPolicies{"re-arm policy",
                                                   {{{RearmPolicy::kManual, "manual"},
                                                     {RearmPolicy::kAfterHold, "hold"},
                                                     {RearmPolicy::kAfterStop, "stop"}}}};
std::string_view to_string(RearmPolicy p) { return kRearmPolicies.name(p); }
RearmPolicy parse_rearm_policy(std::string_view text) { return kRearmPolicies.parse(text); }

std::optional<LinkReport> LinkPlant::link_report() const {
  LinkReport r;
  r.state = std::string(to_string(state()));
  const link::BoardState board = board_state();
  r.board_state = board == link::BoardState::kRunning ? "running"
                  : board == link::BoardState::kHold  ? "hold"
                                                      : "stopped";
  r.status = status();
  r.rtt_s = counters_.rtt_s.load();
  counters_.for_each([&](const char* name, const std::atomic<std::uint64_t>& value) {
    r.counters.emplace_back(name, value.load());
  });
  return r;
}

LinkPlant::LinkPlant(const LinkOptions& options) : options_(options), socket_(Endpoint{0x7F000001, 0}) {
  renew_client_id();
}

// A session id that differs between runs and between sessions (the board refuses ids it has seen).
void LinkPlant::renew_client_id() {
  const std::uint32_t previous = client_id_;
  do {
    client_id_ = static_cast<std::uint32_t>(std::chrono::steady_clock::now().time_since_epoch().count()) ^
                 static_cast<std::uint32_t>(::getpid()) << 16;
  } while (client_id_ == 0 || client_id_ == previous);
  cookie_ = 0;
  rechallenged_ = true;  // the session it opens is a new one
}

void LinkPlant::send(const link::Payload& p) {
  std::uint8_t buffer[link::kMaxDatagram];
  const std::size_t n =
      link::encode(link::Message{++counter_, p}, options_.key ? &*options_.key : nullptr, buffer);
  if (socket_.send_to(options_.board, {buffer, n})) ++counters_.sent;
}

void LinkPlant::send_hello() {
  link::Hello hello;
  hello.client_id = client_id_;
  hello.command_period_s = options_.command_period_s;
  hello.measurement_period_s = options_.measurement_period_s;
  hello.cookie = cookie_;
  send(hello);
}

bool LinkPlant::rearm_by_policy(link::BoardState board) const {
  return (board == link::BoardState::kHold && options_.rearm != RearmPolicy::kManual) ||
         (board == link::BoardState::kStopped && options_.rearm == RearmPolicy::kAfterStop);
}

std::string LinkPlant::status() const {
  std::string text = "link " + std::string(to_string(state())) + " (board " +
                     (board_state() == link::BoardState::kRunning ? "running"
                      : board_state() == link::BoardState::kHold  ? "hold"
                                                                  : "stopped") +
                     "): rtt " + std::to_string(static_cast<long>(1e6 * counters_.rtt_s.load())) + " us";
  counters_.for_each([&](const char* name, const std::atomic<std::uint64_t>& value) {
    text += ", " + std::string(name) + " " + std::to_string(value.load());
  });
  return text;
}

void LinkPlant::connect() {
  state_.store(LinkState::kConnecting);
  const double deadline = monotonic_s() + options_.connect_timeout_s;
  std::string last_error = "no answer";
  while (monotonic_s() < deadline) {
    send_hello();
    const double retry = monotonic_s() + 0.1;
    bool again = false;  // say hello again at once (a challenge, a new id)
    while (!again && monotonic_s() < retry) {
      const std::size_t count = socket_.receive(batch_, 20);
      for (std::size_t i = 0; i < count && !again; ++i) {
        if (!(batch_.from(i) == options_.board)) continue;
        link::Message m;
        const auto result = link::decode(batch_.datagram(i), options_.key ? &*options_.key : nullptr, m);
        if (result != link::DecodeError::kOk) {
          last_error = std::string(link::to_string(result));
          continue;
        }
        if (const auto* err = std::get_if<link::Error>(&m.payload)) {
          if (err->code == link::Error::kClientIdUsed) {  // (a clash with an earlier session's id)
            renew_client_id();
            again = true;
            continue;
          }
          // Busy passes once the other client has been silent for the board's stop time (a
          // session we just left, say): ask again until the timeout, then say so.
          if (err->code == link::Error::kBusy) {
            last_error = std::string("the board refused: ") + err->text.data();
            continue;
          }
          throw std::runtime_error(options_.board.to_string() + ": the board refused: " + err->text.data());
        }
        const auto* ack = std::get_if<link::HelloAck>(&m.payload);
        if (!ack || ack->client_id != client_id_) continue;
        cookie_ = ack->cookie;
        if (!(ack->flags & link::HelloAck::kOpen)) {  // the board's challenge: say hello with its cookie
          ++counters_.challenges;
          last_error = "the board's cookie challenge went unanswered";
          again = true;
          continue;
        }
        replay_.start_at(m.counter);
        rechallenged_ = false;
        board_state_.store(ack->state);
        options_.measurement_period_s = ack->measurement_period_s;
        board_stop_s_ = ack->watchdog_stop_s;
        takes_pushes_.store(ack->flags & link::HelloAck::kPushes);
        last_measurement_time_ = monotonic_s();
        state_.store(LinkState::kConnected);
        // What came after the ack in the same batch is the session's (its first measurements).
        for (std::size_t j = i + 1; j < count; ++j) take(j, monotonic_s());
        // The session is open; wait for its first measurement, so that measure() never returns
        // the zeros of no measurement at all.
        const double first = monotonic_s() + 1.0;
        while (newest_measurement_ == 0 && monotonic_s() < first) {
          take_measurements(monotonic_s());
          if (newest_measurement_ == 0) ::usleep(500);
        }
        if (newest_measurement_ == 0)
          throw std::runtime_error(options_.board.to_string() + ": session open, but no measurement came");
        return;
      }
    }
  }
  state_.store(LinkState::kLost);
  throw std::runtime_error(options_.board.to_string() + ": no session within " +
                           std::to_string(options_.connect_timeout_s) + " s (" + last_error + ")");
}

Measurement LinkPlant::measure() {
  Measurement m = measurement_;
  const LinkState s = state_.load(std::memory_order_relaxed);
  if (s == LinkState::kDegraded) m.status |= kStatusLinkDegraded;
  if (s == LinkState::kLost || s == LinkState::kConnecting) m.status |= kStatusLinkLost;
  return m;
}

void LinkPlant::send_command(const Command& c, double now) {
  link::Command out;
  out.seq = ++command_seq_;
  out.time_s = now;
  out.target = c.target;
  // ARM goes on every command until a measurement shows the board running: an ARM lost on the
  // way must not leave the board stopped.
  if (rearm_request_.exchange(false, std::memory_order_relaxed)) {
    arming_ = true;
    first_armed_seq_ = out.seq;
  }
  if (arming_) out.flags |= link::Command::kArm;
  sent_at_[out.seq % sent_at_.size()] = now;
  send(out);
  last_sent_ = c;
  last_send_time_ = now;
}

void LinkPlant::set_external_force(const ExternalForce& f) {
  if (!takes_pushes() || f.body != ExternalForce::Body::kTrunk) return;
  const double now = monotonic_s();
  if (f.force == last_push_ && last_push_time_ >= 0 &&
      now - last_push_time_ < options_.command_period_s - 1e-4)
    return;
  link::Push p;
  p.seq = ++push_seq_;
  p.time_s = now;
  p.force = f.force;
  bool clamped = false;
  for (double& x : p.force)
    if (std::abs(x) > link::kMaxPushN) x = std::copysign(link::kMaxPushN, x), clamped = true;
  if (clamped) ++counters_.pushes_clamped;
  send(p);
  ++counters_.pushes_sent;
  last_push_ = f.force;
  last_push_time_ = now;
}

bool LinkPlant::take(std::size_t i, double now) {
  if (!(batch_.from(i) == options_.board)) {
    ++counters_.unexpected_source;
    return false;
  }
  link::Message m;
  const auto result = link::decode(batch_.datagram(i), options_.key ? &*options_.key : nullptr, m);
  if (result == link::DecodeError::kBadTag || result == link::DecodeError::kMissingTag) {
    ++counters_.auth_failures;
    return false;
  }
  if (result != link::DecodeError::kOk) {
    ++counters_.malformed;
    return false;
  }
  // A challenge carries no state and is answered before the replay window: a board that
  // restarted counts its messages from 1 again. The session it then opens starts a new window
  // and new sequence numbers.
  const auto* ack = std::get_if<link::HelloAck>(&m.payload);
  if (ack && ack->client_id == client_id_ && !(ack->flags & link::HelloAck::kOpen)) {
    ++counters_.challenges;
    cookie_ = ack->cookie;
    rechallenged_ = true;
    send_hello();
    return false;
  }
  if (ack && ack->client_id == client_id_ && rechallenged_) {
    rechallenged_ = false;
    replay_.reset();
    newest_measurement_ = newest_echo_ = 0;
    arming_ = options_.rearm == RearmPolicy::kAfterStop;  // a new session starts stopped
    first_armed_seq_ = command_seq_ + 1;
  }
  if (!replay_.accept(m.counter)) {
    ++counters_.replayed;
    return false;
  }
  if (ack && ack->client_id == client_id_) {  // a reconnection answered
    board_state_.store(ack->state);
    takes_pushes_.store(ack->flags & link::HelloAck::kPushes);
    cookie_ = ack->cookie;
    last_measurement_time_ = now;
    return false;
  }
  if (const auto* err = std::get_if<link::Error>(&m.payload)) {
    ++counters_.refusals;
    // The board has seen this id in an earlier session (it lost us to another client
    // meanwhile): ask again under a new one.
    if (err->code == link::Error::kClientIdUsed) renew_client_id();
    return false;
  }
  const auto* meas = std::get_if<link::Measurement>(&m.payload);
  if (!meas) return false;
  ++counters_.received;
  if (meas->seq <= newest_measurement_) {  // older than the newest: reordered, never used
    ++counters_.reordered;
    return false;
  }
  if (newest_measurement_ != 0 && meas->seq > newest_measurement_ + 1)
    counters_.lost += meas->seq - newest_measurement_ - 1;
  newest_measurement_ = meas->seq;
  if (meas->last_applied_command > newest_echo_ && meas->last_applied_command <= command_seq_) {
    newest_echo_ = meas->last_applied_command;
    counters_.rtt_s.store(now - sent_at_[newest_echo_ % sent_at_.size()]);
  }
  measurement_.time = meas->board_time_s;
  measurement_.wrench.force = meas->force;
  measurement_.wrench.moment = meas->moment;
  measurement_.encoder = meas->encoder;
  measurement_.up = meas->up;
  measurement_.status = meas->status;
  if (meas->state != link::BoardState::kRunning) measurement_.status |= kStatusBoardHeld;
  board_state_.store(meas->state);
  if (arming_ && meas->state == link::BoardState::kRunning && meas->last_applied_command >= first_armed_seq_)
    arming_ = false;  // armed
  last_measurement_time_ = now;
  return true;
}

void LinkPlant::take_measurements(double now) {
  bool measured = false;
  // At most a propagation period's worth of a flood: the rest waits for the next call.
  std::size_t count = 0;
  for (std::size_t read = 0; read < 1024 && (count = socket_.receive(batch_, 0)) != 0; read += count)
    for (std::size_t i = 0; i < count; ++i) measured |= take(i, now);
  // The policy judges the newest state, and only when this thread kept up: after a stall of it
  // the backlog is old, and when it overflowed it lost the newest (the safe stop after a HOLD).
  const bool kept_up = now - last_take_ <= options_.lost_after_periods * options_.measurement_period_s;
  last_take_ = now;
  if (measured && kept_up && rearm_by_policy(board_state_.load()) && !arming_) {
    arming_ = true;
    first_armed_seq_ = command_seq_ + 1;
    ++counters_.rearms;
  }
  const double silent = now - last_measurement_time_;
  const LinkState s = silent > options_.lost_after_periods * options_.measurement_period_s ? LinkState::kLost
                      : silent > options_.degraded_after_periods * options_.measurement_period_s
                          ? LinkState::kDegraded
                          : LinkState::kConnected;
  state_.store(s);
  // Lost: ask again for the session, ten times a second (same session id, so the board knows
  // us; it will not resume motion until rearm()).
  if (s == LinkState::kLost && now - last_hello_ >= 0.1) {
    send_hello();
    last_hello_ = now;
    ++counters_.reconnect_attempts;
  }
}

void LinkPlant::advance(const Command& command) {
  const double now = monotonic_s();
  // Silent past the board's stop time (this thread was not scheduled): the board has ended our
  // stream, and only our hello with its cookie resumes it. Say it now rather than when the link
  // is found lost.
  if (last_send_time_ >= 0 && now - last_send_time_ > board_stop_s_ && now - last_hello_ >= 0.1) {
    send_hello();
    last_hello_ = now;
    ++counters_.reconnect_attempts;
  }
  if (command.target != last_sent_.target || last_send_time_ < 0 ||
      now - last_send_time_ >= options_.command_period_s - 1e-4)
    send_command(command, now);
  take_measurements(now);
}

}  // namespace robian
