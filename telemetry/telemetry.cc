#include "telemetry/telemetry.h"

#include <algorithm>
#include <cmath>

namespace robian {
namespace {
constexpr double kLowest = 1e-7, kGrowth = 1.02;
const int kBins = static_cast<int>(std::ceil(std::log(1e1 / kLowest) / std::log(kGrowth))) + 2;
}  // namespace

std::string_view to_string(Task task) {
  switch (task) {
    case Task::kPropagation:
      return "propagation";
    case Task::kPhotograph:
      return "photograph";
    case Task::kBackprop:
      return "backprop_costs";
    case Task::kGradient:
      return "gradient";
    case Task::kUpdate:
      return "update";
    case Task::kWaitPhotograph:
      return "wait_photograph";
    case Task::kWaitUpdate:
      return "wait_update";
    case Task::kReplay:
      return "replay";
    case Task::kCount:
      break;
  }
  return "?";
}

DurationStats::DurationStats() : bins_(kBins, 0) {}

void DurationStats::add(double s) {
  if (!(s >= 0.0)) s = 0.0;
  ++count_;
  sum_ += s;
  max_ = std::max(max_, s);
  int bin = s <= kLowest ? 0 : 1 + static_cast<int>(std::log(s / kLowest) / std::log(kGrowth));
  ++bins_[std::min(bin, kBins - 1)];
}

double DurationStats::percentile(double p) const {
  if (count_ == 0) return 0.0;
  const double wanted = std::clamp(p, 0.0, 1.0) * static_cast<double>(count_);
  std::uint64_t seen = 0;
  for (int b = 0; b < kBins; ++b) {
    seen += bins_[b];
    if (static_cast<double>(seen) >= wanted) return std::min(max_, kLowest * std::pow(kGrowth, b));
  }
  return max_;
}

void TimingSummary::add(const TaskEvent& e) {
  const int t = static_cast<int>(e.task);
  if (t < 0 || t >= static_cast<int>(Task::kCount)) return;
  duration[t].add(e.end - e.start);
  if (e.flags & TaskEvent::kOverrun) ++overruns[t];
  if (e.flags & TaskEvent::kDeadlineMiss) ++deadline_misses[t];
  if (e.task == Task::kPropagation) propagation_lateness.add(e.start - e.release);
}

std::uint64_t TimingSummary::total_deadline_misses() const {
  std::uint64_t n = 0;
  for (auto m : deadline_misses) n += m;
  return n;
}

}  // namespace robian
