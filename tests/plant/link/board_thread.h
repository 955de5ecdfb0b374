// The rig of the link tests: the board emulator on a thread of the test, and a client driven
// like the engine's propagation task would drive it.
#pragma once

#include <atomic>
#include <chrono>
#include <thread>

#include "plant/link/board_server.h"
#include "plant/link/link_plant.h"

namespace robian::testing {

struct BoardThread {
  explicit BoardThread(const BoardOptions& o = {}) : server(TorsoConfig{}, o) {
    thread = std::thread([this] { server.run(stop); });
  }
  ~BoardThread() {
    stop = true;
    thread.join();
  }
  BoardServer server;
  std::atomic<bool> stop{false};
  std::thread thread;
};

// Drives the plant at about 1 kHz for `ms` with a fixed target.
inline void drive(LinkPlant& plant, const Command& c, int ms) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  while (std::chrono::steady_clock::now() < until) {
    plant.advance(c);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

// The same with a target that changes at every call, so that every call sends a new command.
inline void drive_changing(LinkPlant& plant, int ms) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  Command c;
  while (std::chrono::steady_clock::now() < until) {
    c.target[0] = c.target[0] > 0 ? -0.01 : 0.01;
    plant.advance(c);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

}  // namespace robian::testing
