// One table per enum, both ways: every name parses back to its value, an alias parses but is
// never the name given, and an unknown name is refused with the names there are.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "base/enum_names.h"
#include "engine/ctrnn.h"
#include "engine/tdbptt.h"
#include "plant/plant.h"
#include "plant/pushes.h"
#include "plant/torso_config.h"
#include "runtime/controller_config.h"

namespace robian {
namespace {

enum class Colour { kRed, kGreen, kBlue };
constexpr EnumNames<Colour, 4> kColours{
    "colour",
    {{{Colour::kRed, "red"}, {Colour::kGreen, "green"}, {Colour::kBlue, "blue"}, {Colour::kRed, "rouge"}}}};

std::string refusal(auto parse, std::string_view text) {
  try {
    parse(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(EnumNames, NamesParseBackAndAliasesAreAcceptedButNeverGiven) {
  for (Colour c : {Colour::kRed, Colour::kGreen, Colour::kBlue})
    EXPECT_EQ(kColours.parse(kColours.name(c)), c);
  EXPECT_EQ(kColours.parse("rouge"), Colour::kRed);
  EXPECT_EQ(kColours.name(Colour::kRed), "red");
  EXPECT_EQ(refusal([](std::string_view s) { return kColours.parse(s); }, "pink"),
            "unknown colour \"pink\" (expected red, green or blue)");
  EXPECT_EQ(refusal([](std::string_view s) { return kColours.parse(s); }, ""),
            "unknown colour \"\" (expected red, green or blue)");
  static_assert(kColours.name(Colour::kBlue) == "blue");  // usable at compile time
}

// The product's enums: each name round-trips, and a refusal lists the names.
TEST(EnumNames, TheProductsEnumsRoundTrip) {
  for (ErrorMode m : {ErrorMode::kPaper, ErrorMode::kSensitivity, ErrorMode::kClosedLoop})
    EXPECT_EQ(parse_error_mode(to_string(m)), m);
  for (ForceInput f : {ForceInput::kMeasured, ForceInput::kPushEstimate})
    EXPECT_EQ(parse_force_input(to_string(f)), f);
  for (StepRule r : {StepRule::kGradient, StepRule::kNormalized}) EXPECT_EQ(parse_step_rule(to_string(r)), r);
  for (InitRule r : {InitRule::kTable3, InitRule::kScaled}) EXPECT_EQ(parse_init_rule(to_string(r)), r);
  for (Activation a : {Activation::kTanh, Activation::kLogistic})
    EXPECT_EQ(parse_activation(to_string(a)), a);
  for (CommandPath p : {CommandPath::kHold, CommandPath::kInterpolate, CommandPath::kSpline})
    EXPECT_EQ(parse_command_path(to_string(p)), p);
  for (PushProfile p : {PushProfile::kRectangular, PushProfile::kSmooth})
    EXPECT_EQ(parse_push_profile(to_string(p)), p);
  for (Axis a : {Axis::kX, Axis::kY, Axis::kZ}) EXPECT_EQ(parse_axis(to_string(a)), a);
  EXPECT_EQ(parse_axis("X"), Axis::kX);
  EXPECT_EQ(to_string(Axis::kX), "x");
  EXPECT_EQ(refusal(parse_error_mode, "magic"),
            "unknown error mode \"magic\" (expected paper, sensitivity or closed_loop)");
  EXPECT_EQ(refusal(parse_activation, "relu"), "unknown activation \"relu\" (expected tanh or logistic)");
  EXPECT_EQ(refusal(parse_axis, "w"), "unknown axis \"w\" (expected x, y or z)");
}

}  // namespace
}  // namespace robian
