// The balance controller's parts (balance_controller.h), each with one job and no threads of its
// own; the controller owns one of each and calls them from its tasks. Allocation-free after
// construction.
//   StoredRecord     the layout of a stored state in the ring from P to the learner
//   ErrorInjector    the error e_j of a stored state, per error mode (eq. 4 and ours)
//   FallbackGuard    the learning side's judge of whole windows: revert, or hold at neutral
//   ParameterAverage the running average of the published sets, for freezing
#pragma once

#include <array>
#include <cstdint>
#include <limits>

#include "engine/ctrnn.h"
#include "runtime/controller_config.h"

namespace robian {

// A stored state's record, word by word (each a double's bits but the first two): its writer (P)
// and its reader (the photograph) use these offsets and nothing else.
struct StoredRecord {
  int n = 0, d = 0, o = 0;  // neurons, driven neurons, outputs
  static constexpr int kStep = 0, kVersion = 1;
  int y_prev() const { return 2; }                 // n: y of the step before (eq. 8's inputs)
  int f() const { return 2 + n; }                  // d: f_j = sigma'(x_j) of the step
  int error() const { return 2 + n + d; }          // o: e_j (ErrorInjector)
  int cost() const { return 2 + n + d + o; }       // 3: (F / scale)^2 per axis
  int none() const { return cost() + 3; }          // 3: the model's push estimate (d / scale)^2
  int encoder_none() const { return cost() + 6; }  // 3: the encoders' push estimate
  int words() const { return cost() + 9; }
  static StoredRecord of(const NetworkSpec& spec) {
    return {spec.size(), spec.topology.driven(), spec.topology.outputs};
  }
};

// The error e_j injected for a stored state (appendix B2 leaves it to the criterion):
//   paper (eq. 4):  e_j = gain_j F_j(k + 1), the first consequence of the state's output;
//   sensitivity:    e_j = gain_j sum_l s_l F_j(k + 1 + l), the loop's response weights s_l
//                   (loop_sensitivity), so the state waits `lookahead` more periods;
//   closed loop:    the state's own period-mean force over the scale, the cost signal the
//                   learner's loop model back-propagates from.
class ErrorInjector {
 public:
  static constexpr int kSlots = 8;  // periods of force kept, more than any lookahead
  using ForceRing = std::array<std::array<double, 3>, kSlots>;  // period-mean forces by step % kSlots

  explicit ErrorInjector(const ControllerConfig& config);
  // Periods of later force the error needs beyond the next one (5 in the sensitivity mode).
  int lookahead() const { return lookahead_; }
  double error(int j, std::uint64_t step, const ForceRing& force) const;

 private:
  ErrorMode mode_;
  std::array<double, 6> weights_{};
  int lookahead_ = 0;
  std::array<double, 3> gain_{};
  double force_scale_N_ = 1.0;
};

// The fallback guard (docs/experiment.md, "Guards"), on the stored steps: over every window of
// guard_window_s, per axis, the measured cost sum F^2 against the smaller of the two estimates of
// what no control would have cost (the loop model's push estimate and the encoders'), judged only
// on axes pushed above a 0.5 N RMS floor; the window's ratio is its worst judged axis's. A window
// worse than revert_above asks for the best set a window has ended with (or, when no window was
// ever within the limit, for a hold at neutral); one better than every earlier makes the
// learner's set then the best.
class FallbackGuard {
 public:
  FallbackGuard(const ControllerConfig& config, const Parameters& initial);
  bool enabled() const { return window_steps_ > 0; }

  struct Judged {
    bool judged = false;  // a window ended with an axis to judge
    double ratio = 0.0;   // its cost over no control's
    bool new_best = false;
  };
  // One stored step's costs (StoredRecord's nine, from cost()); `current` is the learner's set
  // as it is taken; `holding`: the masses are held, nothing of the network to judge.
  Judged add(const std::array<double, 9>& costs, const Parameters& current, bool holding);

  enum class Verdict { kNone, kRevert, kHold };
  // What the windows judged since the last call ask, once: put best() back, or hold at neutral.
  // A revert that does not help (the next judged window still above the limit: a best set that
  // no longer holds, as on a robot rocking on its soles) holds at neutral.
  Verdict take();
  // P tripped on what the windows cannot judge (the oscillation watch: the loop oscillating on its
  // own; the fall trip: a fall under the network): as a window above the limit, the next take()
  // puts best() back, or holds if that did not help before; the window under way starts again,
  // for the set put back.
  void report_trip();
  const Parameters& best() const { return best_; }
  // A new set (a reset or a load) is the best so far, not yet judged.
  void restart(const Parameters& p);
  // After a hold, the learner tries `p` (ControllerConfig::retry_s): restart(p), and the window
  // under way, which the hold filled, starts again.
  void retry(const Parameters& p);

 private:
  int window_steps_ = 0;
  double revert_above_ = 1.0, force_scale_N_ = 1.0;
  std::array<double, 3> cost_{}, none_{}, encoder_none_{};
  int steps_ = 0;
  double best_ratio_ = std::numeric_limits<double>::infinity();
  Parameters best_;
  bool revert_pending_ = false;
  bool reverted_ = false;  // the last verdict put best() back, and no window has been within the limit since
};

// The oscillation watch (docs/experiment.md, "Guards"), in P: a trip that needs no estimate of
// the pushes, for a loop that oscillates on its own. A push's answer dies out once the push ends;
// a limit cycle keeps the sensor's force changing from period to period. A slice of kSlice_s is
// active when, on some axis, the period-mean force changed by more than `oscillation_N` from one
// period to the next in at least half its periods: a count, so that the one large change of a
// push's edge does not make a slice active, and the smooth pushes of the learning schedules, with
// their gaps, never make `oscillation_s` of active slices in a row. A run whose last slice's mean
// change is under half its first's is a transient dying on its own (a plant starting up), not
// judged: its slices count again from the next. Otherwise P probes: it holds the
// masses at neutral for kProbe_s. If the changes then stop (fewer than half the periods of the
// probe's second half above the level), the loop made them: a trip, as the trip's (a hold at
// neutral; while learning with the guard on, its revert instead, OscillationWatch's caller
// says). A second is what a biped rocking on the edges of its soles, at 20 N, needs to calm
// down once its masses stop (half a second was too short: measured on biped.json's seed 22). Otherwise the
// plant shakes on its own (a person, a vibration): the probe ends, and the next one needs twice the time. The
// measured force only: the same on the bolted trunk, the biped and a link, whatever the loop model gets wrong
// (the biped's rocking on its soles, which the push estimates count as pushes). Allocation-free and noexcept.
class OscillationWatch {
 public:
  static constexpr double kSlice_s = 0.5, kProbe_s = 1.0;
  explicit OscillationWatch(const ControllerConfig& config);
  bool enabled() const { return needed_slices_ > 0; }

  enum class Action { kNone, kProbe, kRelease, kTrip };
  // One propagation period's mean force (N, the weight removed); `held`: the masses are held at
  // neutral already (the guard, the trip) or follow the identification's excitation, nothing of
  // the loop to watch. kProbe: hold the masses
  // from this step on, while probing(); kRelease: the probe cleared the loop; kTrip: it did not.
  Action add(const std::array<double, 3>& force, bool held) noexcept;
  bool probing() const { return probe_left_ > 0; }
  // The periods are no longer consecutive (a lost link, a board that held): changes start over.
  void restart() noexcept;

 private:
  void start_over() noexcept;
  int slice_steps_ = 1, probe_steps_ = 2, needed_slices_ = 0;
  double level_N_ = 1.0;
  std::array<double, 3> last_{};
  std::array<int, 3> above_{};    // per axis, periods of this slice (or probe half) above the level
  std::array<double, 3> size_{};  // per axis, the slice's sum of |change|
  double first_size_ = 0.0;       // the worst axis's mean |change| in the first active slice of the run
  bool known_ = false;
  int steps_ = 0, active_slices_ = 0, probe_left_ = 0;
};

// The running average of the published parameter sets over about `updates` of them (a mean over
// the first ones, then exponential: Polyak averaging), for freezing: the last set carries the
// noise of its last few windows, the average much less of it. updates 0: no average.
class ParameterAverage {
 public:
  ParameterAverage(double updates, const Parameters& initial) : updates_(updates), average_(initial) {}
  // The sets before leave the average (a revert, a reset): it starts over with the next one.
  void restart() { count_ = 0; }
  // Takes the newest set; returns the average after it (the set itself with no average).
  const Parameters& add(const Parameters& p);

 private:
  double updates_;
  Parameters average_;
  std::uint64_t count_ = 0;
};

}  // namespace robian
