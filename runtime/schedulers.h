// Two schedulers, one task code (the BalanceController's Measure, P and learning tasks):
//
//   run_lockstep   one thread and a virtual clock: every sensor period the plant advances,
//                  every propagation period P runs, every learning period A-D run right after
//                  that P. Deterministic (same inputs, same bits) and as fast as the CPU allows.
//   run_realtime   two threads on the monotonic clock with absolute-deadline sleeps: the
//                  propagation thread (Measure every sensor period, P every propagation
//                  period) and the learning thread (A-D every learning period). SCHED_FIFO,
//                  memory locking and CPU pinning when permitted, a warning in the result
//                  otherwise. The propagation thread never waits on the learner. With a
//                  ClockedPlant (a simulated torso), a third thread steps the plant on its own
//                  clock, every sensor period, half a period after each release of the
//                  propagation thread, and applies its pushes, as the robot's board does; the
//                  propagation thread only reads its newest measurement and posts commands.
//
// Both write a TaskEvent for every task instance and call the observer from a thread that is
// neither of the two (lockstep: between periods, on its only thread), which is where
// telemetry is drained, settings changed and progress shown.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "plant/plant.h"
#include "plant/pushes.h"
#include "runtime/balance_controller.h"
#include "runtime/clocked_plant.h"
#include "telemetry/lockfree.h"
#include "telemetry/telemetry.h"

namespace robian {

struct Schedule {
  double sensor_period_s = 0.001;
  int sensor_per_propagation = 10;    // P every 10 ms (§5.2)
  int propagation_per_learning = 10;  // learning every 100 ms (§5.2)
  double propagation_period_s() const { return sensor_period_s * sensor_per_propagation; }
  double learning_period_s() const { return propagation_period_s() * propagation_per_learning; }
  void validate() const;  // throws std::invalid_argument naming the field
};

// What a run does each sensor period besides the controller: the external disturbance, and a
// hook that sees every measurement (for statistics; called on the propagation thread, so it
// must not block or allocate).
using Disturbance = std::function<std::array<double, 3>(double)>;
// A push schedule as a run's disturbance, its clock starting at plant time `origin`; none for null.
Disturbance pushes_of(PushSchedule* pushes, double origin = 0.0);

struct RunPlan {
  double seconds = 1.0;
  // The external force on the trunk at plant time t (none if empty; pushes_of() makes it of a
  // push schedule). Called every sensor period on the thread that steps the plant: the
  // propagation thread, while the plant takes pushes (Plant::disturbable(), asked at every step: a
  // plant that takes none is given none, and none is reported), or a clocked plant's own
  // (clocked_plant below, which the real-time executor hands it to, calling it once on the caller's
  // thread as it does). It must not block or allocate.
  Disturbance disturbance;
  bool learn = true;  // run the learning tasks at all
  std::function<void(const Measurement&, const std::array<double, 3>& external)> on_measurement;
  // Called every `observe_every_s` of run time (lockstep) or wall time (real time), with the
  // run time reached. Returning false stops the run.
  std::function<bool(double)> observer;
  double observe_every_s = 0.1;
  // Real time only: ask for SCHED_FIFO, CPU pinning and locked memory (the tests turn it off
  // under sanitizers, whose shadow memory cannot be locked). A ThreadSanitizer build never takes
  // them: TSan's own spin locks starve under SCHED_FIFO.
  bool realtime_privileges = true;
  // Real time only: the plant (the one run_realtime is given) steps on its own thread, which
  // applies `disturbance` (run_realtime hands it over: ClockedPlant::set_disturbance), and the
  // external force a measurement is recorded with is the one applied with it
  // (ClockedPlant::applied_push). Lockstep runs ignore it and step the plant on their only thread
  // as always.
  ClockedPlant* clocked_plant = nullptr;
};

struct RunResult {
  double simulated_s = 0.0;
  double wall_s = 0.0;
  std::vector<std::string> warnings;  // real-time privileges that could not be had
  bool stopped_early = false;
};

// Both write the task events into the controller's streams (BalanceController::streams()).
RunResult run_lockstep(Plant& plant, BalanceController& controller, const Schedule& schedule,
                       const RunPlan& plan);

RunResult run_realtime(Plant& plant, BalanceController& controller, const Schedule& schedule,
                       const RunPlan& plan);

// Sets flush-to-zero and denormals-are-zero for the calling thread, returning the previous
// mode; long windows of saturated neurons would otherwise slow down on denormals.
unsigned enable_flush_to_zero();
void restore_float_mode(unsigned previous);

}  // namespace robian
