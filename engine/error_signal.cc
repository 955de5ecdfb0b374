#include "engine/error_signal.h"

#include <cmath>
#include <stdexcept>

#include "engine/format.h"

namespace robian {

std::string_view to_string(Axis axis) {
  switch (axis) {
    case Axis::kX:
      return "x";
    case Axis::kY:
      return "y";
    case Axis::kZ:
      return "z";
  }
  return "?";
}

Axis parse_axis(std::string_view name) {
  if (name == "x" || name == "X") return Axis::kX;
  if (name == "y" || name == "Y") return Axis::kY;
  if (name == "z" || name == "Z") return Axis::kZ;
  throw std::invalid_argument(cat("unknown axis \"", name, "\" (expected x, y or z)"));
}

void ForceErrorSignal::validate(int outputs) const {
  if (static_cast<int>(channels.size()) != outputs)
    throw std::invalid_argument(
        cat("force error signal has ", channels.size(), " channels, the network has ", outputs, " outputs"));
  for (std::size_t j = 0; j < channels.size(); ++j) {
    const int a = static_cast<int>(channels[j].axis);
    if (a < 0 || a > 2) throw std::invalid_argument(cat("channel ", j, " has no valid axis"));
    if (!std::isfinite(channels[j].gain))
      throw std::invalid_argument(cat("channel ", j, " gain is not finite: ", channels[j].gain));
  }
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(offset[a]))
      throw std::invalid_argument(
          cat("offset on ", to_string(static_cast<Axis>(a)), " is not finite: ", offset[a]));
}

void ForceErrorSignal::compute(const Wrench& wrench, Eigen::Ref<Eigen::VectorXd> e) const {
  // eq. 4: e_X = F_X, e_Y = F_Y (minus the weight), e_Z = F_Z, each scaled per output.
  for (std::size_t j = 0; j < channels.size(); ++j) {
    const auto a = static_cast<std::size_t>(channels[j].axis);
    e[static_cast<Eigen::Index>(j)] = channels[j].gain * (wrench.force[a] - offset[a]);
  }
}

}  // namespace robian
