// External pushes on the trunk (paper §6.2-6.3): successive short pushes and pulls on C1 along
// X, then Z (and Y), of variable amplitude and duration, with quiet gaps, bounded by the
// force at which the biped would topple. A schedule is drawn from a seed, so an experiment
// can replay the same pushes, or draw a fresh schedule of the same kind for steering.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

#include "plant/plant.h"  // Axis

namespace robian {

// How a push's force rises and falls over its duration.
//   kRectangular: the full force at once, for the whole duration (a shove against a stop);
//   kSmooth:      F sin^2(pi tau / duration), a smooth rise and fall with zero slope at both
//                 ends, like a hand pushing (docs/plant.md, "Pushes"): half the impulse of
//                 the rectangular push of the same peak.
enum class PushProfile { kRectangular, kSmooth };

std::string_view to_string(PushProfile profile);
PushProfile parse_push_profile(std::string_view name);  // throws std::invalid_argument

struct Push {
  double start_s = 0.0;
  double duration_s = 0.0;
  Axis axis = Axis::kX;
  double force_N = 0.0;  // signed peak: positive pushes along +axis, negative pulls
  PushProfile profile = PushProfile::kRectangular;
  double end_s() const { return start_s + duration_s; }
  // The force at time t (0 outside [start_s, end_s[).
  double force_at(double t) const;
  // The impulse it gives between t0 and t1 (N s), exactly.
  double impulse_between(double t0, double t1) const;
};

struct PushPhase {
  Axis axis = Axis::kX;
  int count = 6;                               // pushes in this phase
  std::array<double, 2> amplitude_N{10, 30};   // |force| drawn uniformly in this range
  std::array<double, 2> duration_s{0.2, 0.6};  // each push's length
  std::array<double, 2> gap_s{0.8, 2.0};       // quiet time before each push
  double pull_fraction = 0.5;                  // probability that a push is a pull
  PushProfile profile = PushProfile::kRectangular;
};

struct PushScheduleConfig {
  // The most pushes a schedule may hold (about 160 MB); validate() refuses a length that could
  // hold more, before anything is drawn.
  static constexpr long kMaxPushes = 4'000'000;
  // The longest length_s whose schedule cannot exceed kMaxPushes, whatever the draws.
  double longest_length_s() const;
  std::uint64_t seed = 1;
  double start_s = 2.0;            // quiet time before the first phase
  double toppling_limit_N = 40.0;  // no amplitude may exceed it
  std::vector<PushPhase> phases;   // applied one after the other, repeated until `length_s`
  double length_s = 60.0;          // the schedule ends here (pushes past it are dropped)

  // Throws std::invalid_argument naming the field and value.
  void validate() const;
};

// Reads a "robian-pushes" file; throws FileError naming the file, field and value.
PushScheduleConfig load_push_schedule(const std::filesystem::path& path);

class PushSchedule {
 public:
  PushSchedule() = default;
  // Draws the pushes from config.seed.
  explicit PushSchedule(const PushScheduleConfig& config);

  const std::vector<Push>& pushes() const { return pushes_; }
  // Moves every scheduled push by `seconds` (to replay a schedule later on a running plant).
  void shift(double seconds);

  // Total force on C1 at time t (world frame, N): scheduled pushes plus live ones.
  // Allocation-free; fastest when t does not decrease between calls.
  std::array<double, 3> force_at(double t);

  // A push from the GUI's buttons, starting at `now`. Up to kMaxLive at once; returns false
  // (and does nothing) if the value is not finite or all slots are busy.
  static constexpr int kMaxLive = 8;
  bool push_now(Axis axis, double force_N, double duration_s, double now);
  void clear_live() { live_count_ = 0; }

 private:
  std::vector<Push> pushes_;  // sorted by start, not overlapping
  std::size_t cursor_ = 0;    // first push that may still be active
  double last_t_ = 0.0;
  std::array<Push, kMaxLive> live_{};
  int live_count_ = 0;
};

}  // namespace robian
