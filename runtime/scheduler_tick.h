// What the two schedulers share (runtime/schedulers.h): one sensor period of the plant with the
// controller's tasks, and the learning instance's events. Internal to the runtime: included by
// schedulers.cc and realtime.cc only.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "base/monotonic_clock.h"
#include "runtime/schedulers.h"

namespace robian::scheduling {

// One sensor period of the plant with the controller's tasks: the code both schedulers share.
// Returns true when this tick ran P.
struct Tick {
  Plant& plant;
  BalanceController& controller;
  const Schedule& schedule;
  const RunPlan& plan;
  Command command;
  const ClockedPlant* clocked = nullptr;  // real time with the plant on its own thread
  // P at the instants of the plant's own time (Plant::propagates_on_plant_time: a board): the
  // first sensor period whose measurement has reached the next multiple of the propagation period
  // and one sensor period more. A board's boards take their targets at the step that starts at a
  // multiple; the measurement of that step ends one sensor period later, and P there leaves its
  // command the whole period, less that sensor period, to reach the board before the next tick.
  // (P at the multiple itself saw the board just before its tick: a command quicker than a sensor
  // period made that tick, a slower one the next, and the board then counted ticks without a new
  // command and commands overtaken, 0.4-1.0 % of its ticks.)
  bool on_plant_time = plant.propagates_on_plant_time();
  double next_p = -std::numeric_limits<double>::infinity();
  std::uint64_t p_count = 0;

  bool due(long k, double t) {
    if (!on_plant_time) return k % schedule.sensor_per_propagation == 0;
    const double h = schedule.sensor_period_s, period = schedule.propagation_period_s();
    if (next_p == -std::numeric_limits<double>::infinity())  // the first P: at the first instant
      next_p = std::ceil((t - h - 0.5 * h) / period) * period + h;
    if (t < next_p - 0.5 * h) return false;
    next_p = (std::floor((t - h + 0.5 * h) / period) + 1.0) * period + h;  // (after a gap: no catching up)
    return true;
  }

  // Measure, and P if due; P's event is filled in.
  bool run(long k, double release, TaskEvent* p_event, double (*clock)()) {
    const Measurement m = plant.measure();
    // Asked at every step: a link's board may say otherwise after a reconnection. A plant that
    // takes no push is given none, and none is reported.
    Disturbable* const pushed = clocked ? nullptr : plant.disturbable();
    const std::array<double, 3> external = clocked                      ? clocked->applied_push()
                                           : pushed && plan.disturbance ? plan.disturbance(m.time)
                                                                        : std::array<double, 3>{};
    if (pushed) pushed->set_external_force({ExternalForce::Body::kTrunk, external});
    controller.measure(m);
    if (plan.on_measurement) plan.on_measurement(m, external);
    const bool p = due(k, m.time);
    if (p) {
      const double start = clock();
      command = controller.propagate(m.time, external);
      const double end = clock();
      *p_event = TaskEvent{p_count++, Task::kPropagation, 0, release, start, end};
    }
    plant.advance(command);
    return p;
  }
};

inline void emit_learning(EngineStreams& streams, std::uint64_t index, double release, double start,
                          const BalanceController::StageTimes& t, double next_release, double period) {
  auto event = [&](Task task, double s, double e) {
    std::uint32_t flags = 0;
    if (e > next_release) flags |= TaskEvent::kOverrun;
    if (task == Task::kUpdate && e > next_release) flags |= TaskEvent::kDeadlineMiss;
    if (task == Task::kWaitPhotograph && e - release >= period) flags |= TaskEvent::kDeadlineMiss;
    streams.learning_events.write(TaskEvent{index, task, flags, release, s, e});
  };
  event(Task::kWaitPhotograph, release, start);
  event(Task::kPhotograph, start, t.a);
  event(Task::kBackprop, t.a, t.b);
  event(Task::kGradient, t.b, t.c);
  event(Task::kWaitUpdate, t.c, t.c);  // D never waits for P here: the triple buffer
  event(Task::kUpdate, t.c, t.d);
  event(Task::kReplay, t.d, std::max(t.d, t.r));
}

inline double wall_clock() { return monotonic_s(); }

}  // namespace robian::scheduling
