// The plant interface over the board link (docs/link-protocol.md): the engine, the experiment
// and the CLI drive a board (or `robian-board`) as they drive the ODE torso.
//
// advance() sends the command when it changed, or once per command period, and takes every
// measurement that has arrived; measure() gives the newest. Nothing here blocks: the real-time
// scheduler paces the calls. External forces cannot be applied to a real robot from here (people
// push it): set_external_force() sends the trunk's push only to an emulated board that takes them
// (its hello_ack says so, takes_pushes()), and does nothing otherwise.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "plant/link/link_protocol.h"
#include "plant/link/udp_socket.h"
#include "plant/plant.h"

namespace robian {

// When the client re-arms the board by itself. A board stops on its own (HOLD when commands stop
// coming for its hold time, a safe stop after its stop time); resuming is the client's decision.
enum class RearmPolicy {
  kManual,     // only on rearm(): an operator decides
  kAfterHold,  // after a HOLD while the link is up (transient loss or a stall of either end)
  kAfterStop,  // after a HOLD or a safe stop (the masses went back to neutral): for unattended runs
};
std::string_view to_string(RearmPolicy p);
// "manual", "hold" or "stop"; throws std::invalid_argument naming the value otherwise.
RearmPolicy parse_rearm_policy(std::string_view text);

struct LinkOptions {
  Endpoint board;
  std::optional<link::Key> key;
  double command_period_s = 0.01;
  double measurement_period_s = 0.001;
  double connect_timeout_s = 5.0;
  int degraded_after_periods = 3;  // no measurement for this many measurement periods
  int lost_after_periods = 30;
  RearmPolicy rearm = RearmPolicy::kManual;
  // Send the trunk's pushes (set_external_force) to a board that takes them: the experiment's or
  // the workbench's choice (--board-pushes); without it, none is sent whatever the board takes.
  bool pushes = false;
};

enum class LinkState { kConnecting, kConnected, kDegraded, kLost };
std::string_view to_string(LinkState s);

struct LinkCounters {
  // lost: sequence gaps at arrival (a reordered measurement counts there, then as reordered).
  // replayed: datagrams the replay window refused, which is where duplicates land (a duplicate
  // repeats its counter and cannot be told from a replay).
  std::atomic<std::uint64_t> sent{0}, received{0}, lost{0}, reordered{0};
  std::atomic<std::uint64_t> malformed{0}, auth_failures{0}, replayed{0}, unexpected_source{0};
  std::atomic<double> rtt_s{0.0};  // the newest round trip: command sent -> measurement echoing it
  std::atomic<std::uint64_t> reconnect_attempts{0}, challenges{0}, rearms{0}, refusals{0}, pushes_sent{0};
  std::atomic<std::uint64_t> pushes_clamped{0};

  // Every counter with its name, in the order the link status shows them (the workbench's
  // status bar, the report's "link" block).
  template <class F>
  void for_each(F&& f) const {
    f("sent", sent), f("received", received), f("lost", lost), f("reordered", reordered);
    f("replayed", replayed), f("malformed", malformed), f("auth_failures", auth_failures);
    f("unexpected_source", unexpected_source), f("reconnect_attempts", reconnect_attempts);
    f("challenges", challenges), f("rearms", rearms), f("refusals", refusals), f("pushes_sent", pushes_sent);
    f("pushes_clamped", pushes_clamped);
  }
};

class LinkPlant : public Plant, public Disturbable {
 public:
  explicit LinkPlant(const LinkOptions& options);

  // The handshake: hello until hello_ack, within connect_timeout_s; a board busy with another
  // client is asked again until then (its session ends once that client has been silent for the
  // board's stop time). Throws std::runtime_error naming the board and what went wrong.
  void connect();

  // A board cannot be put back at rest from here, and its session's sequence numbers must go
  // on increasing (the board refuses a command whose seq is not above the last): nothing to do.
  void reset() override {}
  void advance(const Command& command) override;
  // The newest measurement, with kStatusLinkDegraded or kStatusLinkLost when the link is, and
  // kStatusBoardHeld when the board reported itself not running (HOLD or stopped).
  Measurement measure() override;
  double period() const override { return options_.measurement_period_s; }
  // Sends the trunk's push when it changed or once per command period, each component within
  // the push message's +-link::kMaxPushN (beyond it: clamped and counted).
  void set_external_force(const ExternalForce& f) override;
  void clear_external_forces() override { set_external_force({}); }
  // Pushed only while we push and the board takes them (takes_pushes).
  Disturbable* disturbable() override { return takes_pushes() ? this : nullptr; }
  // The board's command ticks fall on its time's multiples of the command period.
  bool propagates_on_plant_time() const override { return true; }
  // A run begins (a stage, a Start): ARM again unless the policy is manual, after a safe stop
  // too. A stage that starts after the board stopped between stages, while the next controller
  // was made, must not find it stopped; a manual policy leaves every ARM to its operator.
  void resume() override {
    if (options_.rearm != RearmPolicy::kManual) rearm();
  }
  // We push and the board applies our pushes (robian-board --client-pushes): known once connected.
  bool takes_pushes() const { return options_.pushes && takes_pushes_.load(std::memory_order_relaxed); }
  // The board takes pushes (its hello_ack said so), whether or not we send any.
  bool board_takes_pushes() const { return takes_pushes_.load(std::memory_order_relaxed); }

  LinkState state() const { return state_.load(std::memory_order_relaxed); }
  link::BoardState board_state() const { return board_state_.load(std::memory_order_relaxed); }
  const LinkCounters& counters() const { return counters_; }
  // One line for a status bar: the link's state, the board's, the round trip and every counter.
  std::string status() const;
  std::optional<LinkReport> link_report() const override;
  // Sets ARM on the commands from the next one on, until the board reports running (after its
  // watchdog held or stopped it).
  void rearm() { rearm_request_.store(true, std::memory_order_relaxed); }

 private:
  void send_command(const Command& c, double now);
  void take_measurements(double now);
  // One received datagram (batch_ entry i) of the session; true for a measurement taken.
  bool take(std::size_t i, double now);
  void send(const link::Payload& p);
  void send_hello();
  void renew_client_id();
  bool rearm_by_policy(link::BoardState board) const;

  LinkOptions options_;
  UdpSocket socket_;
  ReceiveBatch batch_{16, link::kMaxDatagram};
  std::uint64_t counter_ = 0;
  std::uint32_t client_id_ = 0;
  std::uint64_t cookie_ = 0;   // the board's cookie for our address, from its hello_ack
  bool rechallenged_ = false;  // the next open hello_ack starts a new session (a restarted board)
  link::ReplayWindow replay_;
  std::uint64_t command_seq_ = 0;
  Command last_sent_;
  double last_send_time_ = -1.0;
  std::uint64_t push_seq_ = 0;
  std::array<double, 3> last_push_{};
  double last_push_time_ = -1.0;
  std::atomic<bool> takes_pushes_{false};  // (read from any thread: the workbench's)
  std::array<double, 64> sent_at_{};       // send time of command seq % 64, for the round trip
  std::uint64_t newest_measurement_ = 0, newest_echo_ = 0;
  double last_measurement_time_ = 0.0;
  double last_hello_ = 0.0;
  double board_stop_s_ = 0.5;  // the board's watchdog_stop_s (its hello_ack): past it, our stream is dormant
  double last_take_ = 0.0;     // the previous take_measurements()
  Measurement measurement_;
  std::atomic<LinkState> state_{LinkState::kConnecting};
  std::atomic<link::BoardState> board_state_{link::BoardState::kStopped};
  std::atomic<bool> rearm_request_{false};  // from any thread; taken by advance()
  bool arming_ = true;                      // ARM on every command until the board runs
  std::uint64_t first_armed_seq_ = 1;       // a measurement echoing this or later shows the ARM taken
  LinkCounters counters_;
};

}  // namespace robian
