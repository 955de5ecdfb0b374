#include "runtime/schedulers.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "base/format.h"
#include "base/monotonic_clock.h"
#include "runtime/scheduler_tick.h"

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace robian {

using scheduling::emit_learning;
using scheduling::Tick;
using scheduling::wall_clock;

Disturbance pushes_of(PushSchedule* pushes, double origin) {
  if (!pushes) return {};
  return [pushes, origin](double t) { return pushes->force_at(t - origin); };
}

void Schedule::validate() const {
  if (!(sensor_period_s > 0) || !std::isfinite(sensor_period_s))
    throw std::invalid_argument(cat("sensor_period_s: ", sensor_period_s, ": must be > 0"));
  if (sensor_per_propagation < 1)
    throw std::invalid_argument(
        cat("propagation period: ", sensor_per_propagation, " sensor periods: must be >= 1"));
  if (propagation_per_learning < 1)
    throw std::invalid_argument(
        cat("learning period: ", propagation_per_learning, " propagation periods: must be >= 1"));
}

unsigned enable_flush_to_zero() {
#if defined(__SSE__)
  const unsigned previous = _mm_getcsr();
  _mm_setcsr(previous | 0x8040u);  // FTZ (bit 15) and DAZ (bit 6)
  return previous;
#else
  return 0;
#endif
}

void restore_float_mode(unsigned previous) {
#if defined(__SSE__)
  _mm_setcsr(previous);
#else
  (void)previous;
#endif
}

RunResult run_lockstep(Plant& plant, BalanceController& controller, const Schedule& schedule,
                       const RunPlan& plan) {
  EngineStreams& streams = controller.streams();
  schedule.validate();
  plant.resume();  // a board that stopped on its own since the last run is armed again
  const unsigned float_mode = enable_flush_to_zero();
  RunResult result;
  const double wall_start = monotonic_s();
  const long ticks = std::lround(plan.seconds / schedule.sensor_period_s);
  const long per_learning =
      static_cast<long>(schedule.sensor_per_propagation) * schedule.propagation_per_learning;
  const long observe_ticks = std::max(1L, std::lround(plan.observe_every_s / schedule.sensor_period_s));
  Tick tick{plant, controller, schedule, plan, Command{}};
  long k = 0;
  for (; k < ticks; ++k) {
    TaskEvent p;
    if (tick.run(k, 0.0, &p, &wall_clock)) {
      p.release = p.start;  // the virtual clock is never late
      streams.propagation_events.write(p);
      if (plan.learn && k % per_learning == 0) {
        BalanceController::StageTimes t;
        const double start = monotonic_s();
        controller.learn(&wall_clock, &t);
        emit_learning(streams, static_cast<std::uint64_t>(k / per_learning), start, start, t,
                      std::numeric_limits<double>::infinity(), schedule.learning_period_s());
      }
    }
    if ((k + 1) % observe_ticks == 0 && plan.observer &&
        !plan.observer(static_cast<double>(k + 1) * schedule.sensor_period_s)) {
      result.stopped_early = true;
      ++k;
      break;
    }
  }
  result.simulated_s = static_cast<double>(k) * schedule.sensor_period_s;
  result.wall_s = monotonic_s() - wall_start;
  restore_float_mode(float_mode);
  return result;
}

}  // namespace robian
