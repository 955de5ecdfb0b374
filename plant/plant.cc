#include "plant/plant.h"

#include <stdexcept>

#include "base/enum_names.h"

namespace robian {

constexpr EnumNames<Axis, 6> kAxes{
    "axis",
    {{{Axis::kX, "x"}, {Axis::kY, "y"}, {Axis::kZ, "z"}, {Axis::kX, "X"}, {Axis::kY, "Y"}, {Axis::kZ, "Z"}}}};
std::string_view to_string(Axis axis) { return kAxes.name(axis); }
Axis parse_axis(std::string_view name) { return kAxes.parse(name); }

}  // namespace robian
