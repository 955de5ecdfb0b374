// A simulated plant on its own clock, as the robot is. In real time the torso is the robot's
// stand-in: its steps belong to a thread of their own (run_realtime's plant thread, one step per
// sensor period on the monotonic clock), which also applies the pushes at the plant's time, the way
// the robot's board runs its position loops while people push it. The controller's side, the
// propagation thread, only reads the newest measurement and gives the newest command, as it does
// over the link; neither side ever waits for the other (two triple buffers).
//
//   plant thread (step):         takes the newest command, applies the pending push, steps the
//                                wrapped plant one period, publishes {measurement, push at its time}
//   controller side (Plant API): measure() takes the newest published measurement, applied_push()
//                                the push published with it; advance() publishes a command
//
// Lockstep runs keep calling the wrapped plant directly (deterministic, one thread); tests may
// call step() by hand.
#pragma once

#include <array>
#include <atomic>
#include <functional>
#include <memory>

#include "plant/plant.h"
#include "telemetry/lockfree.h"

namespace robian {

class ClockedPlant final : public Plant {
 public:
  // The force on the trunk (world frame, N) at plant time t; called by step() on the plant's
  // thread, and by set_disturbance() and reset() on the caller's while no thread steps the plant:
  // never from two threads at once, so it may keep state (live pushes) without locks.
  using Disturbance = std::function<std::array<double, 3>(double t)>;

  explicit ClockedPlant(std::unique_ptr<Plant> inner);

  // Set while no thread steps the plant (between runs).
  void set_disturbance(Disturbance disturbance);

  // The plant's side: one period, from the plant's thread only. Allocation-free.
  void step();

  // The controller's side, from one thread at a time.
  void reset() override;  // between runs only: back to rest, time 0, and publishes that
  void advance(const Command& command) override { commands_.publish(command); }
  Measurement measure() override;
  // The push applied from the time of the newest measure() on (0 without a disturbance).
  std::array<double, 3> applied_push() const { return published_.front().push; }
  double period() const override { return inner_->period(); }
  // Not disturbable from the controller's side: its pushes are its own (set_disturbance's, on its
  // own clock), as a board's are people's.
  // A plant that can fall stands up at its next step, on the plant's thread (false: it cannot).
  bool stand_up() override;

 private:
  struct Sample {
    Measurement measurement;
    std::array<double, 3> push{};
  };
  void publish_current();

  std::unique_ptr<Plant> inner_;
  const bool can_fall_;        // the inner plant has feet (asked once, before any thread steps it)
  Disturbable* const pushed_;  // the inner plant's trunk (asked once too), or none
  std::atomic<bool> stand_up_requested_{false};
  Disturbance disturbance_;
  // Plant thread's own: the command it steps with and the push it applies next.
  Command command_;
  std::array<double, 3> push_{};
  TripleBuffer<Command> commands_;
  TripleBuffer<Sample> published_;
};

}  // namespace robian
