// The rig of the link tests: the board emulator on a thread of the test, and a client driven
// like the engine's propagation task would drive it.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <thread>

#include "plant/link/board_server.h"
#include "plant/link/link_plant.h"

namespace robian::testing {

struct BoardThread {
  explicit BoardThread(const BoardOptions& o = {}, const TorsoConfig& torso = {})
      : BoardThread(o, PlantConfig{torso, std::nullopt}) {}
  BoardThread(const BoardOptions& o, const PlantConfig& plant) : server(plant, o) {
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

// Polls `done` every 5 ms for up to `seconds`; true if it came. For what a loaded machine may
// reach late (a watchdog's state, a reconnection): met at once on a quiet one, so the deadline
// is generous and costs nothing when the code is right.
inline bool wait_until(const std::function<bool()>& done, double seconds = 5.0) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done()) {
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// Drives like drive() until `done`, for up to `ms`; true if it came.
inline bool drive_until(LinkPlant& plant, const Command& c, const std::function<bool()>& done,
                        int ms = 3000) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  while (!done()) {
    if (std::chrono::steady_clock::now() >= until) return false;
    plant.advance(c);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

// Drives until the board runs, re-arming after every hold on the way: on a loaded machine a
// stall of the test's thread past the hold time holds the board, which the manual policy
// keeps until a re-arm. True if the board runs after a stretch of driving.
inline bool drive_until_running(LinkPlant& plant, const BoardServer& board, const Command& c, int ms = 3000) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  while (std::chrono::steady_clock::now() < until) {
    drive(plant, c, 100);
    if (board.state() == link::BoardState::kRunning) return true;
    plant.rearm();
  }
  return false;
}

}  // namespace robian::testing
