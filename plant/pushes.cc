#include "plant/pushes.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "base/enum_names.h"
#include "base/format.h"
#include "base/json_config.h"

namespace robian {

constexpr EnumNames<PushProfile, 2> kPushProfiles{
    "push profile", {{{PushProfile::kRectangular, "rectangular"}, {PushProfile::kSmooth, "smooth"}}}};
std::string_view to_string(PushProfile profile) { return kPushProfiles.name(profile); }
PushProfile parse_push_profile(std::string_view name) { return kPushProfiles.parse(name); }

double Push::force_at(double t) const {
  if (!(t >= start_s && t < end_s())) return 0.0;
  if (profile == PushProfile::kRectangular) return force_N;
  const double s = std::sin(M_PI * (t - start_s) / duration_s);
  return force_N * s * s;
}

double Push::impulse_between(double t0, double t1) const {
  const double a = std::max(t0, start_s) - start_s, b = std::min(t1, end_s()) - start_s;
  if (!(b > a)) return 0.0;
  if (profile == PushProfile::kRectangular) return force_N * (b - a);
  // The integral of sin^2(pi tau / T) is tau / 2 - T sin(2 pi tau / T) / (4 pi).
  const double T = duration_s;
  auto primitive = [T](double tau) { return 0.5 * tau - T * std::sin(2.0 * M_PI * tau / T) / (4.0 * M_PI); };
  return force_N * (primitive(b) - primitive(a));
}

void PushScheduleConfig::validate() const {
  if (!(std::isfinite(start_s) && start_s >= 0))
    throw std::invalid_argument(cat("start_s = ", start_s, ": must be >= 0"));
  if (!(std::isfinite(length_s) && length_s > start_s))
    throw std::invalid_argument(cat("length_s = ", length_s, ": must be > start_s"));
  if (!(std::isfinite(toppling_limit_N) && toppling_limit_N > 0))
    throw std::invalid_argument(cat("toppling_limit_N = ", toppling_limit_N, ": must be > 0"));
  if (phases.empty()) throw std::invalid_argument("phases: at least one phase is needed");
  // Bounded before anything is drawn: at most kMaxPushes pushes fit in the schedule, whatever
  // the draws.
  if (length_s > longest_length_s())
    throw std::invalid_argument(cat("length_s = ", length_s, ": more than ", kMaxPushes,
                                    " pushes could fit (the longest schedule of these phases is ",
                                    longest_length_s(), " s)"));
  for (std::size_t i = 0; i < phases.size(); ++i) {
    const PushPhase& p = phases[i];
    const std::string where = cat("phases[", i, "]");
    auto range = [&](const char* what, const std::array<double, 2>& r, double lo) {
      if (!(std::isfinite(r[0]) && std::isfinite(r[1]) && lo <= r[0] && r[0] <= r[1]))
        throw std::invalid_argument(
            cat(where, ".", what, " = [", r[0], ", ", r[1], "]: must satisfy ", lo, " <= min <= max"));
    };
    if (p.count < 1) throw std::invalid_argument(cat(where, ".count = ", p.count, ": must be >= 1"));
    range("amplitude_N", p.amplitude_N, 0.0);
    range("duration_s", p.duration_s, 1e-3);
    range("gap_s", p.gap_s, 0.0);
    if (p.amplitude_N[1] > toppling_limit_N)
      throw std::invalid_argument(cat(where, ".amplitude_N: max ", p.amplitude_N[1],
                                      " N exceeds toppling_limit_N = ", toppling_limit_N, " N"));
    if (!(p.pull_fraction >= 0 && p.pull_fraction <= 1))
      throw std::invalid_argument(cat(where, ".pull_fraction = ", p.pull_fraction, ": must lie in [0, 1]"));
  }
}

double PushScheduleConfig::longest_length_s() const {
  // Each push and its gap take at least the shortest phase's minimum.
  double shortest = std::numeric_limits<double>::infinity();
  for (const PushPhase& p : phases) shortest = std::min(shortest, p.duration_s[0] + p.gap_s[0]);
  return shortest > 0 ? start_s + static_cast<double>(kMaxPushes) * shortest : start_s;
}

PushScheduleConfig load_push_schedule(const std::filesystem::path& path) {
  using Json = ConfigReader::Json;
  const Json root = ConfigReader::load(path);
  const ConfigReader r(path);
  r.header(root, "robian-pushes", 1);
  r.only_keys(root, "", {"seed", "start_s", "length_s", "toppling_limit_N", "phases"});
  PushScheduleConfig c;
  c.seed = static_cast<std::uint64_t>(r.integer(root, "", "seed", 0, INT64_MAX));
  c.start_s = r.number(root, "", "start_s", 0.0, 1e6);
  c.length_s = r.number(root, "", "length_s", c.start_s, 1e6, true);
  c.toppling_limit_N = r.number(root, "", "toppling_limit_N", 0.0, 1e4, true);
  const auto phases = root.find("phases");
  if (phases == root.end() || !phases->is_array() || phases->empty())
    r.fail("phases", "must be a non-empty array");
  for (std::size_t i = 0; i < phases->size(); ++i) {
    const Json& j = (*phases)[i];
    const std::string where = cat("phases[", i, "]");
    r.only_keys(j, where,
                {"axis", "count", "amplitude_N", "duration_s", "gap_s", "pull_fraction", "profile"});
    PushPhase p;
    const std::string axis = r.string(j, where, "axis");
    p.axis = r.checked(where + ".axis", [&] { return parse_axis(axis); });
    p.count = static_cast<int>(r.integer(j, where, "count", 1, 100000));
    p.amplitude_N = r.range(j, where, "amplitude_N", 0.0, 1e4);
    p.duration_s = r.range(j, where, "duration_s", 1e-3, 1e3);
    p.gap_s = r.range(j, where, "gap_s", 0.0, 1e3);
    p.pull_fraction = r.number_or(j, where, "pull_fraction", 0.5, 0.0, 1.0);
    if (j.contains("profile")) {
      const std::string profile = r.string(j, where, "profile");
      p.profile = r.checked(where + ".profile", [&] { return parse_push_profile(profile); });
    }
    c.phases.push_back(p);
  }
  r.checked("", [&] { c.validate(); });
  return c;
}

PushSchedule::PushSchedule(const PushScheduleConfig& config) {
  config.validate();
  std::mt19937_64 rng(config.seed);
  auto uniform = [&](const std::array<double, 2>& r) {
    return r[0] + (r[1] - r[0]) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
  };
  double t = config.start_s;
  // Phases follow one another, and the cycle repeats until the schedule's length.
  for (std::size_t phase = 0;; phase = (phase + 1) % config.phases.size()) {
    const PushPhase& p = config.phases[phase];
    for (int i = 0; i < p.count; ++i) {
      t += uniform(p.gap_s);
      Push push;
      push.start_s = t;
      push.duration_s = uniform(p.duration_s);
      push.axis = p.axis;
      const double amplitude = uniform(p.amplitude_N);
      const bool pull = static_cast<double>(rng() >> 11) * 0x1.0p-53 < p.pull_fraction;
      push.force_N = pull ? -amplitude : amplitude;
      push.profile = p.profile;
      if (push.end_s() > config.length_s) return;
      pushes_.push_back(push);
      t = push.end_s();
    }
  }
}

std::array<double, 3> PushSchedule::force_at(double t) {
  if (t < last_t_) cursor_ = 0;  // time went back (a reset): scan from the start
  last_t_ = t;
  while (cursor_ < pushes_.size() && pushes_[cursor_].end_s() <= t) ++cursor_;
  std::array<double, 3> f{};
  if (cursor_ < pushes_.size()) f[static_cast<int>(pushes_[cursor_].axis)] += pushes_[cursor_].force_at(t);
  // Live pushes: expired ones are dropped by moving the last slot over them.
  for (int i = 0; i < live_count_;) {
    const Push& p = live_[i];
    if (p.end_s() <= t) {
      live_[i] = live_[--live_count_];
      continue;
    }
    f[static_cast<int>(p.axis)] += p.force_at(t);
    ++i;
  }
  return f;
}

bool PushSchedule::push_now(Axis axis, double force_N, double duration_s, double now) {
  if (!(std::isfinite(force_N) && std::isfinite(duration_s) && duration_s > 0 && std::isfinite(now)))
    return false;
  if (live_count_ == kMaxLive) return false;
  live_[live_count_++] = Push{now, duration_s, axis, force_N};
  return true;
}

}  // namespace robian

namespace robian {

void PushSchedule::shift(double seconds) {
  for (Push& p : pushes_) p.start_s += seconds;
  cursor_ = 0;
  last_t_ = 0.0;
}

}  // namespace robian
