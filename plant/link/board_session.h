// The board's side of the link session (docs/link-protocol.md, "Session" and "Rules"), apart
// from its socket, its clock and its torso. Fed each datagram with the time it was read and the
// board's clock at each step, it decides what is applied, what is answered, and what the stream
// carries. BoardServer drives one in real time over UDP; the session's property test and its
// fuzz target drive one on a made-up clock, which is how its rules are checked as properties.
//
// Every rule about time is on the board's monotonic clock. A peer that has not proved its
// address (the hello_ack's cookie) gets one rate-limited reply no larger than its hello, and
// nothing is kept about it. Allocation-free once constructed, except for used_ids_'s growth to
// its bound.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "plant/link/link_protocol.h"
#include "plant/link/udp_socket.h"
#include "plant/pushes.h"

namespace robian {

struct BoardOptions {
  Endpoint bind{0x7F000001, 0};  // loopback; port 0 = any free port (see BoardServer::endpoint)
  std::optional<link::Key> key;
  double watchdog_hold_s = 0.05;             // no valid command this long: HOLD
  double watchdog_stop_s = 0.5;              // this long: safe stop (the masses back to neutral)
  std::optional<PushScheduleConfig> pushes;  // BoardServer's: pushes the emulated people apply
  // Or the session's client says what they apply, in push messages (an experiment driving an
  // emulator from its own schedule). A real robot's board takes none: people push it.
  bool client_pushes = false;
  // A command is late when its delivery took watchdog_hold_s longer than the reference: the
  // quickest delivery that kLateRun consecutive commands all achieved within the last
  // late_reference_s (so one command from a glitching clock moves nothing, and clocks that drift
  // or a path that changes cannot make every later command late for good).
  double late_reference_s = 2.0;
  // Replies to peers without the session (cookie challenges, "busy"): at most this many per
  // second, in bursts of at most reply_burst.
  double reply_rate_hz = 100.0;
  double reply_burst = 20.0;
  // Datagrams read per torso step at most: a flood cannot keep the board from stepping.
  int receive_budget = 1024;
  // The boards' command tick (s; BoardServer's: its torso's command_path.period_s), which a
  // hello's command period must equal: a client that commands at another rate would leave ticks
  // without a command or have its commands overtaken all the time. 0: no tick to match.
  double command_tick_s = 0.0;
};

struct BoardCounters {
  std::atomic<std::uint64_t> received{0}, malformed{0}, bad_tag{0}, replayed{0}, unexpected_source{0};
  std::atomic<std::uint64_t> commands_applied{0}, commands_stale{0}, commands_late{0}, measurements_sent{0};
  std::atomic<std::uint64_t> commands_unapplied{0}, dormant{0};
  std::atomic<std::uint64_t> holds{0}, stops{0}, rearms{0};
  std::atomic<std::uint64_t> sessions{0}, challenges{0}, busy{0}, replies_suppressed{0};
  std::atomic<std::uint64_t> streams_ended{0}, stalls{0}, receive_budget_hits{0}, receive_batches{0};
  std::atomic<std::uint64_t> pushes_taken{0}, pushes_stale{0}, pushes_refused{0}, pushes_expired{0};
  // The boards' command ticks while running (BoardServer's torso): those that found no command
  // newer than the previous tick's, and the commands that were overtaken before any tick took them.
  // A client that sends one command per tick misses ticks when its commands come late.
  std::atomic<std::uint64_t> ticks_without_command{0}, commands_overtaken{0};

  // Every counter with its name, in the order the board's summary prints them: one list for
  // the summary, the tests and anything else that reports them.
  template <class F>
  void for_each(F&& f) const {
    f("datagrams", received), f("commands applied", commands_applied), f("stale", commands_stale);
    f("late", commands_late), f("not applied", commands_unapplied), f("malformed", malformed);
    f("bad tags", bad_tag), f("replayed", replayed), f("from unexpected senders", unexpected_source);
    f("to a dormant session", dormant), f("measurements sent", measurements_sent);
    f("holds", holds), f("stops", stops), f("re-arms", rearms), f("sessions", sessions);
    f("cookie challenges", challenges), f("busy", busy), f("replies suppressed", replies_suppressed);
    f("streams ended", streams_ended), f("stalls", stalls), f("receive budget hits", receive_budget_hits);
    f("receive batches", receive_batches), f("pushes taken", pushes_taken), f("pushes stale", pushes_stale);
    f("pushes refused", pushes_refused), f("pushes expired", pushes_expired);
    f("ticks without a new command", ticks_without_command), f("commands overtaken", commands_overtaken);
  }
};

// What a session needs of its board.
class BoardIo {
 public:
  virtual void send(const link::Payload& p, const Endpoint& to) = 0;
  virtual std::array<double, 3> mass_positions() const = 0;

 protected:
  ~BoardIo() = default;
};

class BoardSession {
 public:
  static constexpr int kLateRun = 8;  // commands that must agree before the late rule's reference moves

  BoardSession(const BoardOptions& options, double step_s, const std::array<std::uint8_t, 16>& cookie_key,
               BoardIo& io, BoardCounters& counters);

  // Every reading of the board's clock goes through here: at a step's start (`expected` one step
  // after the previous reading) and at each batch of datagrams read (`expected` 0). A gap beyond
  // the hold time is the board's own absence (a loaded machine, a debugger), not the client's
  // silence.
  void note_clock(double now, double expected);
  // One datagram (any size, 0 included) read at `now` from `from`.
  void receive(std::span<const std::uint8_t> datagram, const Endpoint& from, double now);
  // The step's watchdog, after the step's datagrams.
  void step(double now);
  // The step's measurement of the torso (seq, echo and state are the session's): sent if the
  // stream carries one at this step.
  void publish(link::Measurement m);
  // The boards' command tick, where their loops take the newest targets (BoardServer's torso, every
  // command period): while running, counts a tick that found no command newer than the last
  // tick's, and the commands applied and then replaced before any tick took them. Returns false
  // for such a tick (running, no new command), true otherwise.
  bool command_tick();

  // What the masses' loops follow: the applied command's targets on the granted axes, a latch
  // where the masses were (HOLD), or neutral (stopped).
  const std::array<double, 3>& targets() const { return targets_; }
  link::BoardState state() const { return state_.load(std::memory_order_relaxed); }
  std::uint64_t last_applied() const { return last_applied_; }
  bool streaming() const { return streaming_; }
  const std::optional<Endpoint>& client() const { return client_; }
  std::uint8_t granted_axes() const { return axes_; }
  // The force the client's pushes apply to the trunk now (zero unless options.client_pushes): the
  // newest push, until the client has been silent for the hold time.
  const std::array<double, 3>& push() const { return push_; }

 private:
  void handle_hello(const link::Message& m, const link::Hello& hello, const Endpoint& from, double now);
  void handle_command(const link::Command& c, double now);
  void handle_push(const link::Push& p, double now);
  void hold(link::BoardState state);
  void reply_to_stranger(const link::Payload& p, const Endpoint& to, double now);
  link::HelloAck ack_for(std::uint32_t client_id, std::uint64_t cookie, bool open) const;
  std::uint64_t cookie_for(const Endpoint& peer, std::uint32_t client_id) const;
  bool session_alive(double now) const { return client_ && now - last_heard_ <= options_.watchdog_stop_s; }
  bool late(double offset, double now);
  void refuse(std::uint32_t code, const char* text, const Endpoint& to, double now);

  BoardOptions options_;
  double step_s_;
  std::array<std::uint8_t, 16> cookie_key_;
  BoardIo& io_;
  BoardCounters& counters_;
  // The session: its client, possibly silent (a session whose client has been silent for
  // watchdog_stop_s is dormant: its stream resumes only on its client's hello with the cookie,
  // and another peer may take the board).
  std::optional<Endpoint> client_;
  std::uint32_t client_id_ = 0;
  std::vector<std::uint32_t> used_ids_;  // client ids of this board's sessions so far
  link::ReplayWindow replay_;
  std::uint8_t axes_ = link::kAxesXYZ;  // granted
  int publish_every_ = 1;               // steps per measurement, granted
  std::uint64_t publish_count_ = 0;     // the stream's steps so far
  std::uint32_t carried_status_ = 0;    // a missed tick since the last measurement sent
  double last_heard_ = 0.0;             // the session client's last valid datagram
  bool streaming_ = false;              // from a proved hello to a safe stop or silence
  bool stream_ends_ = false;            // this step's measurement is the stream's last
  std::uint64_t last_seq_ = 0;          // newest command seq received (not stale, not late)
  std::uint64_t last_applied_ = 0;      // seq of the command whose targets are followed: the echo
  double last_command_time_ = 0.0;      // when the last valid command came
  double last_clock_ = 0.0;             // the board's last reading of its clock (note_clock)
  // The late rule: the last kLateRun commands' offsets (board clock - command time), and the
  // smallest of their maxima in the current and the previous half of late_reference_s.
  std::array<double, kLateRun> recent_offsets_{};
  int recent_count_ = 0, recent_head_ = 0;  // (the count stops at kLateRun)
  double offset_min_now_ = 0.0, offset_min_before_ = 0.0, offset_window_start_ = 0.0;
  bool offset_known_ = false;
  double reply_tokens_ = 0.0, reply_tokens_time_ = 0.0;
  bool clock_started_ = false;
  std::array<double, 3> targets_{};
  std::uint64_t applied_at_tick_ = 0;  // commands_applied at the last command tick
  bool ticking_ = false;               // the last command tick found the board running
  std::array<double, 3> push_{};
  std::uint64_t last_push_seq_ = 0;
  double last_push_time_ = 0.0;
  std::uint64_t measurement_seq_ = 0;
  std::atomic<link::BoardState> state_{link::BoardState::kStopped};
};

}  // namespace robian
