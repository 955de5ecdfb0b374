#include "plant/plant.h"

#include <stdexcept>

#include "engine/base/format.h"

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

}  // namespace robian
