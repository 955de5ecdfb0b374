// The board side of the link (docs/link-protocol.md, "Session"): an emulator of the robot's
// server board that runs the ODE torso in real time and speaks the protocol. One client at a
// time; a watchdog that holds the masses when commands stop and stops safely when they stay
// away, resuming only on an explicit re-arm.
//
// Every rule about time (the watchdog, late commands, a session's life) is on the board's
// monotonic clock, never on the simulated torso's, which lags after a stall of the board and
// then catches up. A peer that has not proved its address (the hello_ack's cookie) gets one
// rate-limited reply no larger than its hello, and nothing is kept about it.
//
// The `robian-board` program runs one; tests run one on a thread. run() and the constructor
// belong to one thread; state() and counters() may be read from any.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "plant/link/link_protocol.h"
#include "plant/link/udp_socket.h"
#include "plant/ode_torso.h"
#include "plant/pushes.h"

namespace robian {

struct BoardOptions {
  Endpoint bind{0x7F000001, 0};  // loopback; port 0 = any free port (see BoardServer::endpoint)
  std::optional<link::Key> key;
  double watchdog_hold_s = 0.05;             // no valid command this long: HOLD
  double watchdog_stop_s = 0.5;              // this long: safe stop (the masses back to neutral)
  std::optional<PushScheduleConfig> pushes;  // pushes the emulated people apply to the trunk
  // A command is late when its delivery took watchdog_hold_s longer than the quickest one of
  // the last late_reference_s (so clocks that drift, or a path that changes, cannot make every
  // later command late for good).
  double late_reference_s = 2.0;
  // Replies to peers without the session (cookie challenges, "busy"): at most this many per
  // second, in bursts of at most reply_burst.
  double reply_rate_hz = 100.0;
  double reply_burst = 20.0;
  // Datagrams read per torso step at most: a flood cannot keep the board from stepping.
  int receive_budget = 1024;
};

struct BoardCounters {
  std::atomic<std::uint64_t> received{0}, malformed{0}, bad_tag{0}, replayed{0}, unexpected_source{0};
  std::atomic<std::uint64_t> commands_applied{0}, commands_stale{0}, commands_late{0}, measurements_sent{0};
  std::atomic<std::uint64_t> holds{0}, stops{0}, rearms{0};
  std::atomic<std::uint64_t> sessions{0}, challenges{0}, busy{0}, replies_suppressed{0};
  std::atomic<std::uint64_t> streams_ended{0}, stalls{0}, receive_budget_hits{0};

  // Every counter with its name, in the order the board's summary prints them: one list for
  // the summary, the tests and anything else that reports them.
  template <class F>
  void for_each(F&& f) const {
    f("datagrams", received), f("commands applied", commands_applied), f("stale", commands_stale);
    f("late", commands_late), f("malformed", malformed), f("bad tags", bad_tag), f("replayed", replayed);
    f("from unexpected senders", unexpected_source), f("measurements sent", measurements_sent);
    f("holds", holds), f("stops", stops), f("re-arms", rearms), f("sessions", sessions);
    f("cookie challenges", challenges), f("busy", busy), f("replies suppressed", replies_suppressed);
    f("streams ended", streams_ended), f("stalls", stalls), f("receive budget hits", receive_budget_hits);
  }
};

class BoardServer {
 public:
  BoardServer(const TorsoConfig& torso, const BoardOptions& options);

  Endpoint endpoint() const { return socket_.local(); }
  // Runs the board in real time, one torso step per sensor period, until `stop` is set.
  void run(const std::atomic<bool>& stop);

  link::BoardState state() const { return state_.load(std::memory_order_relaxed); }
  const BoardCounters& counters() const { return counters_; }
  // The summary robian-board prints when it stops: every counter, named.
  std::string summary() const;

 private:
  void receive_all();
  void handle_hello(const link::Message& m, const link::Hello& hello, const Endpoint& from, double now);
  void handle_command(const link::Command& c, double now);
  void send(const link::Payload& p, const Endpoint& to);
  void reply_to_stranger(const link::Payload& p, const Endpoint& to, double now);
  link::HelloAck ack_for(std::uint32_t client_id, std::uint64_t cookie, bool open) const;
  std::uint64_t cookie_for(const Endpoint& peer, std::uint32_t client_id) const;
  bool session_alive(double now) const { return client_ && now - last_heard_ <= options_.watchdog_stop_s; }
  bool late(double offset, double now);
  bool watchdog(double now);
  void note_clock(double now, double expected);

  TorsoConfig torso_config_;
  BoardOptions options_;
  OdeTorso torso_;
  UdpSocket socket_;
  PushSchedule pushes_;
  std::array<std::uint8_t, 16> cookie_key_{};  // random for each board run
  // The session: its client, possibly silent (a session whose client has been silent for
  // watchdog_stop_s is dormant: its client may resume it, another peer may take the board).
  std::optional<Endpoint> client_;
  std::uint32_t client_id_ = 0;
  std::vector<std::uint32_t> used_ids_;  // client ids of this board's sessions so far
  link::ReplayWindow replay_;
  double last_heard_ = 0.0;         // the session client's last valid datagram
  bool streaming_ = false;          // measurements go to the client: from its hello to a safe stop or silence
  std::uint64_t counter_ = 0;       // our own messages
  std::uint64_t last_applied_ = 0;  // seq of the command being followed
  double last_command_time_ = 0.0;  // when the last valid command came
  double last_clock_ = 0.0;         // the board's last reading of its clock (note_clock)
  // The late rule's reference: the smallest (board clock - command time) in the current and the
  // previous half of late_reference_s.
  double offset_min_now_ = 0.0, offset_min_before_ = 0.0, offset_window_start_ = 0.0;
  bool offset_known_ = false;
  double reply_tokens_ = 0.0, reply_tokens_time_ = 0.0;
  Command targets_;
  std::uint64_t measurement_seq_ = 0;
  std::atomic<link::BoardState> state_{link::BoardState::kStopped};
  BoardCounters counters_;
};

}  // namespace robian
