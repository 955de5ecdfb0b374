#include "base/json_config.h"

#include <cmath>
#include <set>
#include <stdexcept>
#include <vector>

#include "base/format.h"
#include "base/text_file.h"

namespace robian {

nlohmann::json parse_json(std::string_view text) {
  using Event = nlohmann::json::parse_event_t;
  // The keys seen in each open object, innermost last: a key given twice is an error (the
  // JSON library would keep the last one silently).
  std::vector<std::set<std::string>> keys;
  const auto checked = [&keys](int depth, Event event, nlohmann::json& parsed) {
    if ((event == Event::object_start || event == Event::array_start) && depth >= kMaxJsonDepth)
      throw std::invalid_argument(cat("nested deeper than ", kMaxJsonDepth, " levels"));
    if (event == Event::object_start) keys.emplace_back();
    if (event == Event::object_end && !keys.empty()) keys.pop_back();
    if (event == Event::key && !keys.empty() && !keys.back().insert(parsed.get<std::string>()).second)
      throw std::invalid_argument(cat("key \"", parsed.get<std::string>(), "\" given twice in one object"));
    return true;
  };
  return nlohmann::json::parse(text.begin(), text.end(), checked);
}

ConfigReader::Json ConfigReader::load(const std::filesystem::path& path) {
  const std::string text = read_text_file(path);
  try {
    return parse_json(text);
  } catch (const Json::exception& e) {
    throw FileError(path, cat("not valid JSON (", e.what(), ")"));
  } catch (const std::invalid_argument& e) {
    throw FileError(path, cat("not accepted: ", e.what()));
  }
}

void ConfigReader::fail(const std::string& field, const std::string& problem) const {
  throw FileError(source_, field.empty() ? problem : field + ": " + problem);
}

std::string ConfigReader::join(const std::string& where, const char* key) {
  return where.empty() ? std::string(key) : where + "." + key;
}

const ConfigReader::Json& ConfigReader::field(const Json& parent, const std::string& where,
                                              const char* key) const {
  if (!parent.is_object()) fail(where, "must be a JSON object");
  auto it = parent.find(key);
  if (it == parent.end()) fail(join(where, key), "missing");
  return *it;
}

void ConfigReader::header(const Json& root, std::string_view format, int version) const {
  if (!root.is_object()) fail("", cat("the top level must be a JSON object, got ", root.type_name()));
  const Json& f = field(root, "", "format");
  if (!f.is_string() || f.get<std::string>() != format)
    fail("format", cat(f.dump(), ": must be \"", format, "\""));
  const Json& v = field(root, "", "version");
  if (!v.is_number_integer() || v.get<std::int64_t>() != version)
    fail("version", cat(v.dump(), ": this build reads version ", version));
}

void ConfigReader::only_keys(const Json& obj, const std::string& where,
                             std::initializer_list<std::string_view> keys) const {
  only_keys(obj, where, std::span<const std::string_view>(keys.begin(), keys.size()));
}

void ConfigReader::only_keys(const Json& obj, const std::string& where,
                             std::span<const std::string_view> keys) const {
  if (!obj.is_object()) fail(where, "must be a JSON object");
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool known = it.key() == "format" || it.key() == "version" || it.key() == "comment";
    for (std::string_view k : keys) known = known || it.key() == k;
    if (!known) {
      std::string list;
      for (std::string_view k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
      fail(join(where, it.key().c_str()), cat("unknown key (expected one of: ", list, ")"));
    }
  }
}

const ConfigReader::Json& ConfigReader::object(const Json& parent, const std::string& where,
                                               const char* key) const {
  const Json& v = field(parent, where, key);
  if (!v.is_object()) fail(join(where, key), cat(v.dump(), ": must be a JSON object"));
  return v;
}

double ConfigReader::number(const Json& parent, const std::string& where, const char* key, double lo,
                            double hi, bool open_lo) const {
  const Json& v = field(parent, where, key);
  const std::string name = join(where, key);
  if (!v.is_number()) fail(name, cat(v.dump(), ": must be a number"));
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(name, cat(v.dump(), ": must be finite"));
  if (open_lo ? !(x > lo) : !(x >= lo)) fail(name, cat(x, ": must be ", open_lo ? "> " : ">= ", lo));
  if (!(x <= hi)) fail(name, cat(x, ": must be <= ", hi));
  return x;
}

double ConfigReader::number_or(const Json& parent, const std::string& where, const char* key, double fallback,
                               double lo, double hi, bool open_lo) const {
  if (!parent.contains(key)) return fallback;
  return number(parent, where, key, lo, hi, open_lo);
}

std::int64_t ConfigReader::integer(const Json& parent, const std::string& where, const char* key,
                                   std::int64_t lo, std::int64_t hi) const {
  const Json& v = field(parent, where, key);
  const std::string name = join(where, key);
  if (!v.is_number_integer()) fail(name, cat(v.dump(), ": must be an integer"));
  const auto x = v.get<std::int64_t>();
  if (x < lo || x > hi) fail(name, cat(x, ": must lie in [", lo, ", ", hi, "]"));
  return x;
}

bool ConfigReader::boolean(const Json& parent, const std::string& where, const char* key) const {
  const Json& v = field(parent, where, key);
  if (!v.is_boolean()) fail(join(where, key), cat(v.dump(), ": must be true or false"));
  return v.get<bool>();
}

std::string ConfigReader::string(const Json& parent, const std::string& where, const char* key) const {
  const Json& v = field(parent, where, key);
  if (!v.is_string()) fail(join(where, key), cat(v.dump(), ": must be a string"));
  return v.get<std::string>();
}

std::array<double, 3> ConfigReader::vector3(const Json& parent, const std::string& where, const char* key,
                                            double lo, double hi) const {
  const Json& v = field(parent, where, key);
  const std::string name = join(where, key);
  if (!v.is_array() || v.size() != 3) fail(name, cat(v.dump(), ": must be an array of 3 numbers"));
  std::array<double, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
      fail(cat(name, "[", i, "]"), cat(v[i].dump(), ": must be a finite number"));
    out[i] = v[i].get<double>();
    if (out[i] < lo || out[i] > hi)
      fail(cat(name, "[", i, "]"), cat(out[i], ": must lie in [", lo, ", ", hi, "]"));
  }
  return out;
}

std::array<double, 2> ConfigReader::range(const Json& parent, const std::string& where, const char* key,
                                          double lo, double hi) const {
  const Json& v = field(parent, where, key);
  const std::string name = join(where, key);
  if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
    fail(name, cat(v.dump(), ": must be [min, max]"));
  const double a = v[0].get<double>(), b = v[1].get<double>();
  if (!(std::isfinite(a) && std::isfinite(b) && lo <= a && a <= b && b <= hi))
    fail(name, cat(v.dump(), ": must satisfy ", lo, " <= min <= max <= ", hi));
  return {a, b};
}

}  // namespace robian
