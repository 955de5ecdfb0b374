#include "runtime/realtime_executor.h"

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "base/format.h"
#include "base/monotonic_clock.h"
#include "runtime/scheduler_tick.h"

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

}  // namespace

// Keeps the CPUs out of deep idle states while it lives (the kernel's PM QoS request through
// /dev/cpu_dma_latency, as cyclictest makes): waking from them adds tens of microseconds to every
// release. The request holds while the file stays open.
class RealtimeExecutor::NoDeepIdle {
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

RealtimeExecutor::RealtimeExecutor(Plant& plant, BalanceController& controller, const Schedule& schedule,
                                   RunPlan plan)
    : plant_(plant),
      controller_(controller),
      schedule_(schedule),
      plan_(std::move(plan)),
      streams_(controller.streams()),
      ticks_([&] {
        schedule.validate();
        if (!(plan_.seconds >= 0))
          throw std::invalid_argument(cat("run length ", plan_.seconds, " s: must be >= 0"));
        return std::isinf(plan_.seconds) ? std::numeric_limits<long>::max()
                                         : std::lround(plan_.seconds / schedule.sensor_period_s);
      }()),
      privileges_(plan_.realtime_privileges && !kThreadSanitizer) {
  if (plan_.realtime_privileges && kThreadSanitizer)
    warnings_.push_back(
        "a ThreadSanitizer build: no real-time privileges (SCHED_FIFO, pinning, locked memory)");
  // A plant on its own clock applies the run's disturbance itself, on its thread.
  if (plan_.clocked_plant) plan_.clocked_plant->set_disturbance(plan_.disturbance);
  threads_ = 1 + (plan_.clocked_plant ? 1 : 0) + (plan_.learn ? 1 : 0);
  propagation_ = std::thread([this] { propagation_thread(); });
  if (plan_.clocked_plant) plant_thread_ = std::thread([this] { plant_thread(); });
  if (plan_.learn) learner_ = std::thread([this] { learning_thread(); });
  if (privileges_) take_privileges();
}

RealtimeExecutor::~RealtimeExecutor() {
  {
    std::lock_guard lock(mutex_);
    quit_ = true;
    go_.store(false, std::memory_order_release);
  }
  wake_.notify_all();
  for (std::thread* t : {&propagation_, &plant_thread_, &learner_})
    if (t->joinable()) t->join();
}

void RealtimeExecutor::take_privileges() {
  // Memory is locked once per process and stays locked: locking takes a while (every page of
  // the process), which between two runs of an experiment would be a gap in the control.
  static std::atomic<int> lock_state{0};  // 0 not tried, 1 locked, 2 refused
  static std::mutex lock_mutex;
  std::vector<std::string> refused;
  {
    std::lock_guard guard(lock_mutex);
    if (lock_state.load() == 0) lock_state.store(mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 1 : 2);
    if (lock_state.load() == 2) refused.push_back("mlockall refused; memory may page");
  }
  const int cpus = static_cast<int>(std::thread::hardware_concurrency());
  make_realtime(propagation_, 80, cpus >= 2 ? cpus - 1 : -1, refused, "propagation");
  if (learner_.joinable()) make_realtime(learner_, 70, cpus >= 2 ? 0 : -1, refused, "learning");
  if (plant_thread_.joinable()) make_realtime(plant_thread_, 85, cpus >= 2 ? 0 : -1, refused, "plant");
  std::lock_guard lock(mutex_);
  warnings_.insert(warnings_.end(), refused.begin(), refused.end());
}

void RealtimeExecutor::start() {
  if (running_) return;
  plant_.resume();  // a board that stopped on its own since the last run is armed again
  {
    std::lock_guard lock(mutex_);
    if (privileges_) {  // its refusal told once, however many starts
      std::vector<std::string> refused;
      no_deep_idle_ = std::make_unique<NoDeepIdle>(refused);
      for (auto& w : refused)
        if (std::find(warnings_.begin(), warnings_.end(), w) == warnings_.end())
          warnings_.push_back(std::move(w));
    }
    epoch_.first_tick = reached_.load(std::memory_order_relaxed);
    epoch_.base = monotonic_s() + 0.01 - static_cast<double>(epoch_.first_tick) * schedule_.sensor_period_s;
    ++starts_;
    go_.store(true, std::memory_order_release);
  }
  wake_.notify_all();
  running_ = true;
}

void RealtimeExecutor::pause() {
  if (!running_) return;
  std::unique_lock lock(mutex_);
  go_.store(false, std::memory_order_release);
  parked_cv_.wait(lock, [this] { return parked_ == threads_; });
  no_deep_idle_.reset();
  running_ = false;
}

void RealtimeExecutor::rewind() {
  if (running_) throw std::logic_error("RealtimeExecutor::rewind while running: pause first");
  std::lock_guard lock(mutex_);
  reached_.store(0, std::memory_order_relaxed);
  finished_.store(false, std::memory_order_relaxed);
  ++epoch_.rewinds;
}

double RealtimeExecutor::reached_s() const {
  return static_cast<double>(reached_.load(std::memory_order_relaxed)) * schedule_.sensor_period_s;
}

std::vector<std::string> RealtimeExecutor::warnings() const {
  std::lock_guard lock(mutex_);
  return warnings_;
}

bool RealtimeExecutor::await_start(std::uint64_t& seen, Epoch& epoch) {
  std::unique_lock lock(mutex_);
  ++parked_;
  parked_cv_.notify_all();
  // Blocks: a spinning SCHED_FIFO thread would starve the commanding thread.
  wake_.wait(lock, [&] { return quit_ || (go_.load(std::memory_order_relaxed) && starts_ != seen); });
  if (quit_) return false;
  --parked_;
  seen = starts_;
  epoch = epoch_;
  return true;
}

void RealtimeExecutor::propagation_thread() {
  const unsigned float_mode = enable_flush_to_zero();
  const double h = schedule_.sensor_period_s;
  std::optional<scheduling::Tick> tick;  // P's phase and the command held between P's
  std::uint64_t seen = 0, rewinds = 0;
  Epoch e;
  while (await_start(seen, e)) {
    if (!tick || e.rewinds != rewinds)
      tick.emplace(scheduling::Tick{plant_, controller_, schedule_, plan_, Command{}, plan_.clocked_plant});
    rewinds = e.rewinds;
    for (long k = e.first_tick; k < ticks_; ++k) {
      const double release = e.base + static_cast<double>(k) * h;
      sleep_until(release);
      if (!go()) break;
      TaskEvent p;
      if (tick->run(k, release, &p, &monotonic_s)) {
        if (p.start - release >= h) p.flags |= TaskEvent::kDeadlineMiss;
        if (p.end > release + schedule_.propagation_period_s()) p.flags |= TaskEvent::kOverrun;
        streams_.propagation_events.write(p);
      }
      reached_.store(k + 1, std::memory_order_release);
    }
    if (reached_.load(std::memory_order_relaxed) >= ticks_) finished_.store(true, std::memory_order_release);
  }
  restore_float_mode(float_mode);
}

// The plant's own clock: step j half a sensor period after the propagation thread's release j, so
// that release k finds the measurement of plant time k sensor periods (after k steps) and its
// command is taken by step k, as in lockstep. A step that propagation's tick has already been
// run for is made even when a pause comes, so that a run that reaches its end has made exactly
// its ticks' steps.
void RealtimeExecutor::plant_thread() {
  const unsigned float_mode = enable_flush_to_zero();
  const double h = schedule_.sensor_period_s;
  std::uint64_t seen = 0;
  Epoch e;
  while (await_start(seen, e))
    for (long j = e.first_tick; j < ticks_; ++j) {
      sleep_until(e.base + (static_cast<double>(j) + 0.5) * h);
      if (!go() && j >= reached_.load(std::memory_order_acquire)) break;
      plan_.clocked_plant->step();
    }
  restore_float_mode(float_mode);
}

// Each learning instance is released a quarter of a sensor period after the P it follows: the
// first tick of its learning period.
void RealtimeExecutor::learning_thread() {
  const unsigned float_mode = enable_flush_to_zero();
  const double h = schedule_.sensor_period_s, period = schedule_.learning_period_s();
  const long per_learning =
      static_cast<long>(schedule_.sensor_per_propagation) * schedule_.propagation_per_learning;
  std::uint64_t seen = 0;
  Epoch e;
  while (await_start(seen, e))
    for (long i = (e.first_tick + per_learning - 1) / per_learning;; ++i) {
      const double release = e.base + static_cast<double>(i * per_learning) * h + 0.25 * h;
      sleep_until(release);
      if (!go() || finished()) break;
      const double start = monotonic_s();
      BalanceController::StageTimes t;
      // Replay ends by its share of the period, so that the next release finds the task idle.
      const double replay_deadline = controller_.config().replay
                                         ? release + controller_.config().replay->deadline_fraction * period
                                         : std::numeric_limits<double>::infinity();
      controller_.learn(&monotonic_s, &t, replay_deadline);
      scheduling::emit_learning(streams_, static_cast<std::uint64_t>(i), release, start, t, release + period,
                                period);
    }
  restore_float_mode(float_mode);
}

RunResult run_realtime(Plant& plant, BalanceController& controller, const Schedule& schedule,
                       const RunPlan& plan) {
  RealtimeExecutor executor(plant, controller, schedule, plan);
  RunResult result;
  const double wall_start = monotonic_s() + 0.01;  // the first release
  executor.start();
  while (!executor.finished()) {
    std::this_thread::sleep_for(std::chrono::duration<double>(plan.observe_every_s));
    if (plan.observer && !executor.finished() && !plan.observer(executor.reached_s())) {
      result.stopped_early = true;
      break;
    }
  }
  executor.pause();
  result.simulated_s = executor.reached_s();
  result.wall_s = monotonic_s() - wall_start;
  result.warnings = executor.warnings();
  return result;
}

}  // namespace robian
