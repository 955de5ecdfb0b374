// What the engine tells its observers (GUI, CLI, recorder), as fixed-size records in lock-free
// broadcast rings (telemetry/lockfree.h): one StepSample per propagation step (none for
// a step the link had lost, which propagates nothing), one TaskEvent per
// task instance (Fig. 9-11: P, A, B, C, D and the waits A', D'), and the Fig. 10 table made
// from them.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

namespace robian {

struct StepSample {
  double time = 0.0;                 // s, start of the propagation step
  std::array<double, 3> force{};     // period-mean F_X, F_Y - weight, F_Z (N)
  std::array<double, 3> moment{};    // period-mean M_X, M_Y, M_Z (N m)
  std::array<double, 3> output{};    // network outputs y in [-1, 1]
  std::array<double, 3> target{};    // commanded positions (m)
  std::array<double, 3> position{};  // encoder positions (m)
  std::array<double, 3> external{};  // external force on the trunk, if known (N)
  double cost = 0.0;                 // instantaneous cost: sum of squared scaled forces (eq. 1)
  std::uint64_t version = 0;         // parameter set that produced the output
  std::uint64_t step = 0;
  // The network's three force inputs (eq. 5's x_i, in its units: the measured forces or the push
  // estimate over force_scale_N; its three other inputs are position / stroke).
  std::array<double, 3> input{};
  // The error e_j this step stored for the learner (eq. 4; of the state 1 + lookahead steps
  // before, the sensitivity mode's lookahead being 5), or the closed-loop mode's cost signal F /
  // force_scale_N; 0 until a state is stored.
  std::array<double, 3> error{};
  // A robot with feet (the plant's stance at the step's last measurement): the feet bearing
  // weight (bit 0 the right, bit 1 the left; -1 for a plant without feet), whether it lies
  // fallen, both feet's centre of pressure (x, z, m) and its margin inside the support polygon (m).
  int bearing = -1;
  bool fallen = false;
  std::array<double, 2> cop{};
  double margin_m = 0.0;
};

// One per learning iteration (§5: A, B, C, D every learning period), for the learning tab and
// learning.csv: what the iteration did, the step it took, and the parameters' state after it.
// The guard's, the trip's and replay's counts are running totals, so that an observer that
// missed a record still sees every event (as an increase).
struct LearnSample {
  double time = 0.0;  // s, the newest propagation step's time when the iteration ran
  std::uint64_t iteration = 0;
  std::uint32_t outcome = 0;  // engine/tdbptt.h's LearnOutcome
  std::uint32_t flags = 0;
  static constexpr std::uint32_t kLearning = 1;  // learning was on (else the task only took states)
  static constexpr std::uint32_t kClipped = 2;   // the gradient's norm was clipped to clip_norm
  static constexpr std::uint32_t kHolding = 4;   // the guard or the trip holds the masses at neutral
  double loss = 0.0;       // the window's criterion (eq. 9; e y dt summed: either sign); 0 if none computed
  double grad_norm = 0.0;  // 2-norm of the gradient before clipping; 0 when none was computed
  double eta = 0.0;        // the step the iteration's update used (eq. 10's eta, decayed)
  double step_norm =
      0.0;  // |theta after - theta before|: the step actually taken (guard and replay included)
  std::uint64_t version = 0;  // parameter set after the iteration
  // The parameters after the iteration, per group (2-norms): weights into the hidden neurons,
  // into the outputs, the driven neurons' biases; their time constants' least, mean, largest.
  double w_hidden = 0.0, w_output = 0.0, bias = 0.0, tau_min = 0.0, tau_mean = 0.0, tau_max = 0.0;
  double guard_ratio = 0.0;  // the guard's last judged window: cost over no control's; NaN before
  std::uint64_t guard_reverts = 0, guard_new_best = 0, guard_holds = 0, trips = 0;
  std::uint64_t replay_accepted = 0, replay_rejected = 0;
  double replay_ratio = 0.0;  // replay's last minibatch: imagined cost over no control's; NaN before
};

enum class Task : std::uint32_t {
  kPropagation = 0,  // P
  kPhotograph,       // A
  kBackprop,         // B: back-propagated costs
  kGradient,         // C
  kUpdate,           // D: parameter modification
  kWaitPhotograph,   // A': from the learning release to A's start
  kWaitUpdate,       // D': from C's end to D's start (zero here: D never waits on P)
  kReplay,           // R: learning in imagination after D (engine/replay.h; zero without replay)
  kCount
};
std::string_view to_string(Task task);  // "propagation", "photograph", ...

struct TaskEvent {
  std::uint64_t index = 0;  // instance number of the task's period
  Task task = Task::kPropagation;
  std::uint32_t flags = 0;
  double release = 0.0;  // s, when the instance was due
  double start = 0.0, end = 0.0;
  static constexpr std::uint32_t kOverrun = 1;  // ended after the next release
  // P: started a sensor period or more after its release; D: ended after the next learning
  // release (the parameters came too late for it); A': the photograph waited a whole learning
  // period or more.
  static constexpr std::uint32_t kDeadlineMiss = 2;
};

// Running statistics of task durations: mean, an upper percentile from a log-spaced histogram
// (0.1 us to 10 s, 2 % bins), max. Allocation-free once built.
class DurationStats {
 public:
  DurationStats();
  void add(double seconds);
  std::uint64_t count() const { return count_; }
  double mean() const { return count_ ? sum_ / static_cast<double>(count_) : 0.0; }
  double max() const { return max_; }
  double percentile(double p) const;  // p in [0, 1]; the bin's upper edge, capped at max()

 private:
  std::vector<std::uint64_t> bins_;
  std::uint64_t count_ = 0;
  double sum_ = 0.0, max_ = 0.0;
};

// The Fig. 10 table, live: per task, durations, overruns and deadline misses; and the lateness
// of P's start against its release (jitter).
struct TimingSummary {
  std::array<DurationStats, static_cast<int>(Task::kCount)> duration;
  std::array<std::uint64_t, static_cast<int>(Task::kCount)> overruns{}, deadline_misses{};
  DurationStats propagation_lateness;
  void add(const TaskEvent& e);
  std::uint64_t total_deadline_misses() const;
};

}  // namespace robian
