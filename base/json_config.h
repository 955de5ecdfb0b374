// Reading JSON configuration files with errors that name the file, the field and the value:
//   robian-torso.json: actuators.x.stroke_m = -0.02: must be > 0
// Used by every configuration format (plant, push schedules, experiments). Strict: unknown keys
// are errors too, since a misspelt key silently ignored is a wrong experiment.
#pragma once

#include <array>
#include <filesystem>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "base/file_error.h"

namespace robian {

// Parses JSON text, refusing documents nested deeper than kMaxJsonDepth (arrays and objects):
// no file of ours needs more than a few levels, and a deeply nested one would exhaust the stack
// of every code that walks it recursively (printing it, for one); and refusing a key given
// twice in one object, which would otherwise keep its last value silently. Throws
// std::invalid_argument for either, nlohmann's exceptions for syntax.
constexpr int kMaxJsonDepth = 64;
nlohmann::json parse_json(std::string_view text);

class ConfigReader {
 public:
  using Json = nlohmann::json;

  // Parses the file; throws FileError if it cannot be read or is not JSON.
  static Json load(const std::filesystem::path& path);

  explicit ConfigReader(std::filesystem::path source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& problem) const;
  // Runs f (a parse of a name, a validation) and reports its std::invalid_argument as the
  // failure of `field` ("" for the whole file); returns what f returns.
  template <class F>
  auto checked(const std::string& field, F&& f) const -> decltype(f()) {
    try {
      return f();
    } catch (const std::invalid_argument& e) {
      fail(field, e.what());
    }
  }

  // Checks `format` and `version`, then that obj has only the listed keys (and those two).
  void header(const Json& root, std::string_view format, int version) const;
  void only_keys(const Json& obj, const std::string& where,
                 std::initializer_list<std::string_view> keys) const;
  void only_keys(const Json& obj, const std::string& where, std::span<const std::string_view> keys) const;

  const Json& object(const Json& parent, const std::string& where, const char* key) const;
  // A finite number in [lo, hi]; open_lo excludes lo itself.
  double number(const Json& parent, const std::string& where, const char* key, double lo, double hi,
                bool open_lo = false) const;
  double number_or(const Json& parent, const std::string& where, const char* key, double fallback, double lo,
                   double hi, bool open_lo = false) const;
  std::int64_t integer(const Json& parent, const std::string& where, const char* key, std::int64_t lo,
                       std::int64_t hi) const;
  bool boolean(const Json& parent, const std::string& where, const char* key) const;
  std::string string(const Json& parent, const std::string& where, const char* key) const;
  std::array<double, 3> vector3(const Json& parent, const std::string& where, const char* key, double lo,
                                double hi) const;
  // A [min, max] pair with lo <= min <= max <= hi.
  std::array<double, 2> range(const Json& parent, const std::string& where, const char* key, double lo,
                              double hi) const;

 private:
  const Json& field(const Json& parent, const std::string& where, const char* key) const;
  static std::string join(const std::string& where, const char* key);

  std::filesystem::path source_;
};

}  // namespace robian
