// A live engine for a supervisor: the torso, the balance controller and the engine's real-time
// threads (propagation, learning and, for the simulated torso, the plant's clock: one
// RealtimeExecutor, made once and parked between runs), started, paused and commanded from another
// thread (the workbench's GUI thread, or a test). Qt-free. Observers read the controller's telemetry
// streams at their own pace.
//
//   EngineSession s(load_experiment("resources/experiments/paper.json"));
//   s.start();                       // the real-time threads run until pause() or stop()
//   s.push(Axis::kX, 15.0, 0.3);     // a push now, applied by the plant's clock thread
//   s.controller().set_learner_settings(...);   // eta, W_T: taken without stopping
//   s.pause(); s.start();            // resumes where it was
//   s.stop();                        // back to a torso at rest and a fresh network, in place
//   s.stop(); s.start_experiment();  // §6 from rest: stand, learn, steer, on the engine's clock
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "plant/ode_torso.h"
#include "plant/pushes.h"
#include "runtime/balance_controller.h"
#include "runtime/board_plant.h"
#include "runtime/clocked_plant.h"
#include "runtime/experiment.h"
#include "runtime/realtime_executor.h"
#include "runtime/schedulers.h"
#include "runtime/stages.h"
#include "telemetry/lockfree.h"

namespace robian {

class EngineSession {
 public:
  // The plant is the ODE torso on its own clock (a ClockedPlant), or what `plant_factory` makes (a
  // board over the link: its pushes are the people's around the robot, so push() refuses, the
  // schedule does nothing, and the external force in the telemetry is zero).
  explicit EngineSession(const ExperimentConfig& config, PlantFactory plant_factory = {});
  ~EngineSession();  // ends the threads
  EngineSession(const EngineSession&) = delete;
  EngineSession& operator=(const EngineSession&) = delete;

  const ExperimentConfig& config() const { return config_; }

  // Starts (or resumes) the real-time threads from the tick they left; no-op when running.
  void start();
  // Parks the threads (within a learning period) and keeps the torso's and the network's state
  // (and the experiment's stage) for start().
  void pause();
  // The experiment of §6 from where the session is (call stop() first for a torso at rest and a
  // fresh network, with the settings then applied): pauses, then starts with learning off, and
  // the stages stand, learn, then steer with the network frozen for as long as it runs. They
  // count from the plant's time at the experiment's first step (a board's clock runs from its
  // own start) and switch on the thread that applies the pushes, within one sensor period
  // (runtime/stages.h). Learning may still be switched by hand; the next stage sets it.
  void start_experiment();
  // The experiment's current stage; kFree outside an experiment.
  Stage stage() const { return stage_.load(std::memory_order_acquire); }
  // The plant's time at the experiment's first step: the origin of the stages' clock.
  double experiment_origin() const { return origin_.load(std::memory_order_acquire); }
  // Stops and starts over: a torso at rest (a board stays as it is), the network drawn afresh
  // from the seed, no experiment. In place: plant() and controller() (and so its streams()) are
  // the same objects for the session's life, and a reader of the streams reads on into the next run.
  // generation() counts the Stops, for views that clear on one.
  void stop();
  std::uint64_t generation() const { return generation_.load(std::memory_order_acquire); }
  bool running() const { return executor_->running(); }

  // A push on the trunk now, for `duration_s`: queued here, applied by the torso's thread at its
  // next step. False (nothing queued) for a non-finite or non-positive value, or over a board
  // that takes no pushes (a robot's: people push it).
  // At most 8 pushes act at once and 64 wait in the queue; beyond that one is dropped.
  bool push(Axis axis, double force_N, double duration_s);
  // A simulated biped stands up again at its next step (after a fall, or at any time); false for
  // a plant that cannot fall (a trunk bolted down, a board).
  bool stand_up() { return clocked_ && clocked_->stand_up(); }
  // The experiment's push schedule (repeating) on or off.
  void set_scheduled_pushes(bool on) { scheduled_on_.store(on, std::memory_order_relaxed); }
  bool scheduled_pushes() const { return scheduled_on_.load(std::memory_order_relaxed); }
  // The session's pushes (the schedule's and push()'s) reach its plant: a simulated torso, or a
  // board that takes its client's (robian-board --client-pushes).
  bool takes_pushes() const { return !plant_factory_ || plant_->disturbable() != nullptr; }

  Plant& plant() { return *plant_; }
  const Plant& plant() const { return *plant_; }
  BalanceController& controller() { return *controller_; }
  const BalanceController& controller() const { return *controller_; }

  // The plant's clock as its thread last left it (s), and the run's warnings.
  double plant_time() const { return plant_time_.load(std::memory_order_relaxed); }
  std::vector<std::string> warnings() const;

 private:
  void restart_pushes();  // the schedule from its start, no live push, no request left
  std::unique_ptr<RealtimeExecutor> make_executor();
  // The experiment's stage at plant time t (P's thread, at every measurement): learning on or off.
  void follow_stages(double t);

  ExperimentConfig config_;
  PlantFactory plant_factory_;
  std::unique_ptr<Plant> plant_;
  ClockedPlant* clocked_ = nullptr;  // plant_ when it is the simulated torso on its own clock
  std::unique_ptr<BalanceController> controller_;
  PushSchedule scheduled_, live_;
  std::atomic<bool> scheduled_on_{true};
  std::optional<StagePlan> stages_;  // written only while the engine's threads are parked
  bool origin_known_ = false;        // the pushes' thread's, once running
  std::atomic<Stage> stage_{Stage::kFree};
  std::atomic<double> origin_{0.0};

  struct PushRequest {
    double force_N, duration_s;
    std::uint64_t axis;
  };
  std::unique_ptr<RecordStream<PushRequest>> requests_;  // command thread -> the plant's clock thread
  std::unique_ptr<RecordStream<PushRequest>::Reader> request_reader_;
  std::mutex command_mutex_;  // orders the command callers among themselves

  std::atomic<double> plant_time_{0.0};
  std::atomic<std::uint64_t> generation_{0};
  // Last: made once the rest is, and its threads ended before the rest goes.
  std::unique_ptr<RealtimeExecutor> executor_;
};

}  // namespace robian
