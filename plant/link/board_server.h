// The board side of the link (docs/link-protocol.md, "Session"): an emulator of the robot's
// server board that runs the simulated plant (the ODE torso, or the biped) in real time and
// speaks the protocol. Its session rules are BoardSession's; this is the socket, the clock and
// the plant around them. A biped that falls stands up by itself (fall.stand_up_after_s); its
// stance is not on the wire.
//
// The `robian-board` program runs one; tests run one on a thread. run() and the constructor
// belong to one thread; state() and counters() may be read from any.
#pragma once

#include <atomic>
#include <string>

#include "plant/biped_config.h"
#include "plant/link/board_session.h"
#include "plant/link/udp_socket.h"
#include "plant/pushes.h"

namespace robian {

class BoardServer : BoardIo {
 public:
  // Datagrams read per system call.
  static constexpr std::size_t kBatch = 64;

  BoardServer(const PlantConfig& plant, const BoardOptions& options);
  BoardServer(const TorsoConfig& torso, const BoardOptions& options)
      : BoardServer(PlantConfig{torso, std::nullopt}, options) {}

  Endpoint endpoint() const { return socket_.local(); }
  // Runs the board in real time, one torso step per sensor period, until `stop` is set.
  void run(const std::atomic<bool>& stop);

  link::BoardState state() const { return session_.state(); }
  const BoardCounters& counters() const { return counters_; }
  // The summary robian-board prints when it stops: every counter, named.
  std::string summary() const;

 private:
  void send(const link::Payload& p, const Endpoint& to) override;
  std::array<double, 3> mass_positions() const override { return plant_->mass_positions(); }
  void receive_all();

  TorsoConfig torso_config_;
  BoardOptions options_;
  std::unique_ptr<SimulatedPlant> plant_;
  UdpSocket socket_;
  ReceiveBatch batch_{kBatch, link::kMaxDatagram};
  PushSchedule pushes_;
  BoardCounters counters_;
  BoardSession session_;
  std::uint64_t counter_ = 0;  // our own messages
};

}  // namespace robian
