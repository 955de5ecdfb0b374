// The real-time scheduler's threads as an object that lives across runs (docs/architecture.md,
// "The real-time executor"): the propagation thread, the learning thread and, with a ClockedPlant,
// the plant's own, made once with their privileges and parked between runs. run_realtime
// (runtime/schedulers.h) is one executor started, watched and paused; a session keeps one for its
// life, so that Pause and Start neither respawn a thread nor ask for privileges again.
//
//   RealtimeExecutor ex(plant, controller, schedule, plan);  // threads made, parked
//   ex.start();  ...  ex.pause();   // parked at their next release; plant and controller keep
//   ex.start();                     // their state, and the threads go on from the tick they left
//   plant.reset(); controller.reset(p); ex.rewind(); ex.start();      // a fresh run, in place
//
// Each start puts the next tick's release 10 ms from now; propagation's tick k, the plant's step
// and the learning instance keep their phases of run_realtime (schedulers.h): tick k at
// base + k h, the plant's step half a period after it, learning instance i a quarter of a period
// after tick i * (propagation_per_learning * sensor_per_propagation). Ticks, P's and learning's
// instance numbers run on across pauses, so that the telemetry's instances stay in order.
//
// Commands (start, pause, rewind, the destructor) come from one thread at a time, which is never
// one of the executor's.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "runtime/schedulers.h"

namespace robian {

class RealtimeExecutor {
 public:
  // `plan.seconds` bounds the ticks over all starts since construction or the last rewind
  // (+inf: none); `plan.observer` and `observe_every_s` are run_realtime's, unused here. The
  // plant, controller and the plan's callbacks must outlive the executor. Throws
  // std::invalid_argument naming a bad schedule or a negative or non-number length.
  RealtimeExecutor(Plant& plant, BalanceController& controller, const Schedule& schedule, RunPlan plan);
  ~RealtimeExecutor();  // parks and joins the threads
  RealtimeExecutor(const RealtimeExecutor&) = delete;
  RealtimeExecutor& operator=(const RealtimeExecutor&) = delete;

  // Releases the threads from the tick they left (a board is armed again first: Plant::resume).
  // No-op when running.
  void start();
  // Parks the threads at their next release and returns once none runs a task: at most a
  // learning period. No-op when parked.
  void pause();
  // While parked: the next start is a fresh run's (tick 0, instance 0, a neutral command until
  // the first P, the plan's seconds anew), for a plant and controller reset in place. Throws
  // std::logic_error while running.
  void rewind();

  bool running() const { return running_.load(std::memory_order_acquire); }
  // The plan's seconds are reached: propagation and the plant have stopped on their own, and the
  // learning thread stops at its next release; pause() still parks them.
  bool finished() const { return finished_.load(std::memory_order_acquire); }
  // The simulated time the ticks reached, since construction or the last rewind.
  double reached_s() const;
  // Privileges the system refused: at construction, and at a start (deep idle states, told once).
  std::vector<std::string> warnings() const;

 private:
  struct Epoch {
    double base = 0.0;          // tick k's release is base + k h
    long first_tick = 0;        // the tick this start goes on from
    std::uint64_t rewinds = 0;  // a new one: the run starts afresh
  };
  // The calling thread parks until a start it has not run yet, and takes its epoch; false: quit.
  bool await_start(std::uint64_t& seen, Epoch& epoch);
  bool go() const { return go_.load(std::memory_order_acquire); }
  void propagation_thread();
  void plant_thread();
  void learning_thread();
  void take_privileges();

  Plant& plant_;
  BalanceController& controller_;
  const Schedule schedule_;
  const RunPlan plan_;
  EngineStreams& streams_;  // the controller's
  const long ticks_;        // the plan's bound, in ticks
  const bool privileges_;

  mutable std::mutex mutex_;  // guards the epoch, the counters below and the warnings
  std::condition_variable wake_, parked_cv_;
  Epoch epoch_;
  std::uint64_t starts_ = 0;  // the epoch's number
  int parked_ = 0, threads_ = 0;
  bool quit_ = false;
  std::atomic<bool> go_{false};
  std::atomic<bool> running_{false};  // set by the commanding thread, read by any
  std::atomic<bool> finished_{false};
  std::atomic<long> reached_{0};
  std::vector<std::string> warnings_;
  class NoDeepIdle;
  std::unique_ptr<NoDeepIdle> no_deep_idle_;  // held while running

  std::thread propagation_, plant_thread_, learner_;
};

}  // namespace robian
