// An enum's names written once, for both ways (to_string and parse), so that a name and its value
// cannot part and a parse error lists exactly the names there are:
//
//   constexpr EnumNames<StepRule, 2> kStepRules{
//       "step rule", {{{StepRule::kGradient, "gradient"}, {StepRule::kNormalized, "normalized"}}}};
//   std::string_view to_string(StepRule r) { return kStepRules.name(r); }
//   StepRule parse_step_rule(std::string_view s) { return kStepRules.parse(s); }
//
// A value may have aliases (a second name, accepted by parse): they come after its own name,
// which is the one name() gives and the error lists.
#pragma once

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace robian {

template <typename E, std::size_t N>
struct EnumNames {
  const char* what;  // "step rule": the parse error's noun
  std::array<std::pair<E, std::string_view>, N> names;

  constexpr std::string_view name(E e) const {
    for (const auto& [value, text] : names)
      if (value == e) return text;
    return "?";
  }

  // Throws std::invalid_argument: unknown step rule "x" (expected gradient or normalized).
  E parse(std::string_view text) const {
    for (const auto& [value, known] : names)
      if (known == text) return value;
    std::string expected;
    std::size_t listed = 0, own = 0;
    for (std::size_t i = 0; i < N; ++i) own += is_own_name(i);
    for (std::size_t i = 0; i < N; ++i) {
      if (!is_own_name(i)) continue;
      if (listed > 0) expected += listed + 1 == own ? " or " : ", ";
      expected += names[i].second;
      ++listed;
    }
    throw std::invalid_argument(std::string("unknown ") + what + " \"" + std::string(text) + "\" (expected " +
                                expected + ")");
  }

 private:
  // The first name of its value (an alias comes after it).
  constexpr bool is_own_name(std::size_t i) const {
    for (std::size_t j = 0; j < i; ++j)
      if (names[j].first == names[i].first) return false;
    return true;
  }
};

}  // namespace robian
