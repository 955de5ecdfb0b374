// The board side of the link (docs/link-protocol.md, "Session"): an emulator of the robot's
// server board that runs the ODE torso in real time and speaks the protocol. One client at a
// time; a watchdog that holds the masses when commands stop and stops safely when they stay
// away, resuming only on an explicit re-arm.
//
// The `robian-board` program runs one; tests run one on a thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <vector>

#include "plant/link_protocol.h"
#include "plant/ode_torso.h"
#include "plant/pushes.h"
#include "plant/udp_socket.h"

namespace robian {

struct BoardOptions {
  Endpoint bind{0x7F000001, 0};  // loopback; port 0 = any free port (see BoardServer::endpoint)
  std::optional<link::Key> key;
  double watchdog_hold_s = 0.05;             // no valid command this long: HOLD
  double watchdog_stop_s = 0.5;              // this long: safe stop (the masses back to neutral)
  std::optional<PushScheduleConfig> pushes;  // pushes the emulated people apply to the trunk
};

struct BoardCounters {
  std::atomic<std::uint64_t> received{0}, malformed{0}, bad_tag{0}, replayed{0}, unexpected_source{0};
  std::atomic<std::uint64_t> commands_applied{0}, commands_stale{0}, commands_late{0}, measurements_sent{0};
  std::atomic<std::uint64_t> holds{0}, stops{0}, rearms{0};
};

class BoardServer {
 public:
  BoardServer(const TorsoConfig& torso, const BoardOptions& options);

  Endpoint endpoint() const { return socket_.local(); }
  // Runs the board in real time, one torso step per sensor period, until `stop` is set.
  void run(const std::atomic<bool>& stop);

  link::BoardState state() const { return state_.load(std::memory_order_relaxed); }
  const BoardCounters& counters() const { return counters_; }

 private:
  void receive_all(double now);
  void handle(const link::Message& m, const Endpoint& from, double now);
  void send(const link::Payload& p, const Endpoint& to);
  bool may_take(const Endpoint& from) const;

  TorsoConfig torso_config_;
  BoardOptions options_;
  OdeTorso torso_;
  UdpSocket socket_;
  PushSchedule pushes_;
  std::optional<Endpoint> client_;
  std::uint32_t client_id_ = 0;
  std::vector<std::uint32_t> used_ids_;  // client ids of this board's sessions so far
  link::ReplayWindow replay_;
  std::uint64_t counter_ = 0;       // our own messages
  std::uint64_t last_applied_ = 0;  // seq of the command being followed
  double last_command_time_ = 0.0;  // board time of the last valid command
  // The smallest (board time - command time) seen this session: the clocks' offset plus the
  // quickest delivery. A command that took `watchdog_hold_s` longer than that is late.
  double offset_ = 0.0;
  bool offset_known_ = false;
  Command targets_;
  std::uint64_t measurement_seq_ = 0;
  std::atomic<link::BoardState> state_{link::BoardState::kStopped};
  BoardCounters counters_;
};

}  // namespace robian
