#include "runtime/schedulers.h"

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

#include "base/format.h"
#include "base/monotonic_clock.h"

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace robian {
namespace {

// A ThreadSanitizer build never takes the real-time privileges, whatever the plan asks. TSan
// guards its own state with spin locks, so that a SCHED_FIFO thread spinning on one held by a
// thread it preempts, on the same CPU, never lets it run: the EngineSession tests hung so under
// TSan, about once in four runs. (The address-sanitizer tree keeps them: its real-time tests
// need the priority at three times the cost, and it never hung.)
#if defined(__SANITIZE_THREAD__)
constexpr bool kThreadSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
constexpr bool kThreadSanitizer = true;
#else
constexpr bool kThreadSanitizer = false;
#endif
#else
constexpr bool kThreadSanitizer = false;
#endif

}  // namespace

Disturbance pushes_of(PushSchedule* pushes, double origin) {
  if (!pushes) return {};
  return [pushes, origin](double t) { return pushes->force_at(t - origin); };
}
namespace {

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
    const std::array<double, 3> external = clocked            ? clocked->applied_push()
                                           : plan.disturbance ? plan.disturbance(m.time)
                                                              : std::array<double, 3>{};
    // Asked at every step: a link's board may say otherwise after a reconnection.
    if (Disturbable* pushed = clocked ? nullptr : plant.disturbable())
      pushed->set_external_force({ExternalForce::Body::kTrunk, external});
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

void emit_learning(EngineStreams& streams, std::uint64_t index, double release, double start,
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

double wall_clock() { return monotonic_s(); }

}  // namespace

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
                       const RunPlan& plan, EngineStreams& streams) {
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

namespace {

// Real-time privileges for one thread, as far as the system grants them.
void make_realtime(std::thread& thread, int priority, int cpu, std::vector<std::string>& warnings,
                   const char* name) {
  sched_param param{};
  param.sched_priority = priority;
  if (int err = pthread_setschedparam(thread.native_handle(), SCHED_FIFO, &param); err != 0)
    warnings.push_back(cat(name, " thread: SCHED_FIFO priority ", priority, " refused (", std::strerror(err),
                           "); running at normal priority"));
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    if (int err = pthread_setaffinity_np(thread.native_handle(), sizeof set, &set); err != 0)
      warnings.push_back(cat(name, " thread: pinning to CPU ", cpu, " refused (", std::strerror(err), ")"));
  }
}

// Keeps the CPUs out of deep idle states while it lives (the kernel's PM QoS request through
// /dev/cpu_dma_latency, as cyclictest makes): waking from them adds tens of microseconds to every
// release. The request holds while the file stays open.
class NoDeepIdle {
 public:
  explicit NoDeepIdle(std::vector<std::string>& warnings) {
    fd_ = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
    const std::int32_t zero = 0;
    if (fd_ < 0 || ::write(fd_, &zero, sizeof zero) != static_cast<ssize_t>(sizeof zero)) {
      warnings.push_back(cat("/dev/cpu_dma_latency refused (", std::strerror(errno),
                             "): deep idle states may add wake-up latency"));
      if (fd_ >= 0) ::close(fd_);
      fd_ = -1;
    }
  }
  ~NoDeepIdle() {
    if (fd_ >= 0) ::close(fd_);
  }
  NoDeepIdle(const NoDeepIdle&) = delete;
  NoDeepIdle& operator=(const NoDeepIdle&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace

RunResult run_realtime(Plant& plant, BalanceController& controller, const Schedule& schedule,
                       const RunPlan& plan, EngineStreams& streams) {
  schedule.validate();
  plant.resume();  // a board that stopped on its own since the last run is armed again
  // A plant on its own clock applies the run's disturbance itself, on its thread.
  if (plan.clocked_plant) plan.clocked_plant->set_disturbance(plan.disturbance);
  RunResult result;
  const bool privileges = plan.realtime_privileges && !kThreadSanitizer;
  if (plan.realtime_privileges && kThreadSanitizer)
    result.warnings.push_back(
        "a ThreadSanitizer build: no real-time privileges (SCHED_FIFO, pinning, locked memory)");
  // Memory is locked once per process and stays locked: locking takes a while (every page of
  // the process), which between two runs of an experiment would be a gap in the control.
  static std::atomic<int> lock_state{0};  // 0 not tried, 1 locked, 2 refused
  static std::mutex lock_mutex;
  if (privileges) {
    std::lock_guard guard(lock_mutex);
    if (lock_state.load() == 0) lock_state.store(mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 1 : 2);
    if (lock_state.load() == 2) result.warnings.push_back("mlockall refused; memory may page");
  }
  std::optional<NoDeepIdle> no_deep_idle;
  if (privileges) no_deep_idle.emplace(result.warnings);

  const long ticks = std::lround(plan.seconds / schedule.sensor_period_s);
  const double sensor = schedule.sensor_period_s, learning = schedule.learning_period_s();
  std::atomic<bool> go{false}, stop{false};
  std::atomic<long> reached{0};
  double t0 = 0.0;  // written before `go`, read after

  std::thread propagation([&] {
    go.wait(false,
            std::memory_order_acquire);  // blocks: a spinning SCHED_FIFO thread would starve the caller
    const unsigned float_mode = enable_flush_to_zero();
    Tick tick{plant, controller, schedule, plan, Command{}, plan.clocked_plant};
    for (long k = 0; k < ticks && !stop.load(std::memory_order_relaxed); ++k) {
      const double release = t0 + static_cast<double>(k) * sensor;
      sleep_until(release);
      TaskEvent p;
      if (tick.run(k, release, &p, &monotonic_s)) {
        if (p.start - release >= sensor) p.flags |= TaskEvent::kDeadlineMiss;
        if (p.end > release + schedule.propagation_period_s()) p.flags |= TaskEvent::kOverrun;
        streams.propagation_events.write(p);
      }
      reached.store(k + 1, std::memory_order_relaxed);
    }
    stop.store(true, std::memory_order_release);
    restore_float_mode(float_mode);
  });
  // The plant's own clock: step j half a sensor period after the propagation thread's release j, so
  // that release k finds the measurement of plant time k sensor periods (after k steps) and its
  // command is taken by step k, as in lockstep. Exactly `ticks` steps unless the run is stopped.
  std::atomic<bool> halt{false};
  std::thread plant_thread;
  if (plan.clocked_plant)
    plant_thread = std::thread([&] {
      go.wait(false, std::memory_order_acquire);
      const unsigned float_mode = enable_flush_to_zero();
      for (long j = 0; j < ticks && !halt.load(std::memory_order_relaxed); ++j) {
        sleep_until(t0 + (static_cast<double>(j) + 0.5) * sensor);
        plan.clocked_plant->step();
      }
      restore_float_mode(float_mode);
    });
  std::thread learner([&] {
    go.wait(false,
            std::memory_order_acquire);  // blocks: a spinning SCHED_FIFO thread would starve the caller
    if (!plan.learn) return;
    const unsigned float_mode = enable_flush_to_zero();
    // Each learning instance is released a quarter of a sensor period after the P it follows.
    for (std::uint64_t i = 0;; ++i) {
      const double release = t0 + static_cast<double>(i) * learning + 0.25 * sensor;
      sleep_until(release);
      if (stop.load(std::memory_order_acquire)) break;
      const double start = monotonic_s();
      BalanceController::StageTimes t;
      // Replay ends by its share of the period, so that the next release finds the task idle.
      const double replay_deadline = controller.config().replay
                                         ? release + controller.config().replay->deadline_fraction * learning
                                         : std::numeric_limits<double>::infinity();
      controller.learn(&monotonic_s, &t, replay_deadline);
      emit_learning(streams, i, release, start, t, release + learning, learning);
    }
    restore_float_mode(float_mode);
  });
  const int cpus = static_cast<int>(std::thread::hardware_concurrency());
  if (privileges) {
    make_realtime(propagation, 80, cpus >= 2 ? cpus - 1 : -1, result.warnings, "propagation");
    make_realtime(learner, 70, cpus >= 2 ? 0 : -1, result.warnings, "learning");
    if (plant_thread.joinable())
      make_realtime(plant_thread, 85, cpus >= 2 ? 0 : -1, result.warnings, "plant");
  }

  t0 = monotonic_s() + 0.01;
  const double wall_start = t0;
  go.store(true, std::memory_order_release);
  go.notify_all();
  while (!stop.load(std::memory_order_acquire)) {
    std::this_thread::sleep_for(std::chrono::duration<double>(plan.observe_every_s));
    const double at = static_cast<double>(reached.load(std::memory_order_relaxed)) * sensor;
    if (plan.observer && !stop.load(std::memory_order_acquire) && !plan.observer(at)) {
      result.stopped_early = true;
      halt.store(true, std::memory_order_relaxed);
      stop.store(true, std::memory_order_release);
    }
  }
  propagation.join();
  learner.join();
  if (plant_thread.joinable()) plant_thread.join();
  result.simulated_s = static_cast<double>(reached.load()) * sensor;
  result.wall_s = monotonic_s() - wall_start;
  return result;
}

}  // namespace robian
