#include "app/sweep/grid.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "base/format.h"
#include "base/json_config.h"
#include "base/text_file.h"
#include "runtime/experiment.h"

namespace robian::sweep {
namespace {

// The axes with a short name, in the order points and results.csv list them: the scenario and the
// start vary slowest, the seed fastest, so that the seeds of one setting sit side by side.
struct NamedAxis {
  const char* name;
  std::vector<std::string> path;
  bool whole;  // whole numbers only
};
const std::vector<NamedAxis>& named_axes() {
  static const std::vector<NamedAxis> axes{
      {"scenario", {}, false},
      {"init", {"network", "init"}, false},
      {"error_mode", {"error", "mode"}, false},
      {"learn_seconds", {"stages", "learn_s"}, false},
      {"steer_seconds", {"stages", "steer_s"}, false},
      {"window", {"learning", "window"}, true},
      {"eta", {"learning", "eta"}, false},
      {"seed", {"seed"}, true},
  };
  return axes;
}

std::string join(const std::vector<std::string>& parts, const char* sep) {
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : sep) + p;
  return out;
}

std::vector<std::string> split_path(const std::string& key) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (dot == std::string::npos) return parts;
    start = dot + 1;
  }
}

// Numbers print as the experiment file would hold them: 0.001, not 0.0010000000000000000208.
std::string label_of(const Json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) return cat(v.get<double>());
  return v.dump();
}

const Json* find(const Json& doc, const std::vector<std::string>& path) {
  const Json* at = &doc;
  for (const auto& key : path) {
    if (!at->is_object() || !at->contains(key)) return nullptr;
    at = &(*at)[key];
  }
  return at;
}

std::filesystem::path absolute_from(const std::filesystem::path& dir, const std::string& file) {
  return std::filesystem::absolute(dir / file).lexically_normal();
}

class GridReader {
 public:
  explicit GridReader(const std::filesystem::path& source) : source_(source), r_(source.filename()) {}

  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw FileError(source_, field.empty() ? problem : field + ": " + problem);
  }

  // An axis's raw values: a list, or a range {"from", "to", "step"} / {"from", "to", "count", "scale"}.
  std::vector<Json> values(const std::string& where, const Json& spec, bool whole) const {
    std::vector<Json> out;
    if (spec.is_array()) {
      if (spec.empty()) fail(where, "an empty list: give at least one value");
      if (spec.size() > kMaxAxisValues) fail(where, cat(spec.size(), " values: at most ", kMaxAxisValues));
      out.assign(spec.begin(), spec.end());
    } else if (spec.is_object()) {
      out = range(where, spec, whole);
    } else {
      fail(where, cat(spec.dump(),
                      ": expected a list of values or a range {\"from\", \"to\", \"step\" or \"count\"}"));
    }
    for (auto& v : out) {
      if (v.is_number() && whole) {
        const double d = v.get<double>();
        if (d != std::floor(d) || std::abs(d) > 9007199254740992.0)
          fail(where, cat(v.dump(), ": not a whole number"));
        v = static_cast<std::int64_t>(d);
      }
    }
    for (std::size_t i = 0; i < out.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (out[i] == out[j]) fail(where, cat(out[i].dump(), ": given twice"));
    return out;
  }

 private:
  std::vector<Json> range(const std::string& where, const Json& spec, bool whole) const {
    r_.only_keys(spec, where, {"from", "to", "step", "count", "scale"});
    const double from = r_.number(spec, where, "from", -1e300, 1e300);
    const double to = r_.number(spec, where, "to", -1e300, 1e300);
    if (!(from <= to)) fail(where, cat("from ", from, " is above to ", to));
    if (spec.contains("step") == spec.contains("count")) fail(where, "give exactly one of step and count");
    std::vector<double> grid;
    if (spec.contains("step")) {
      if (spec.contains("scale")) fail(where + ".scale", "goes with count, not step");
      const double step = r_.number(spec, where, "step", 0.0, 1e300, true);
      // The last value counts when it is within rounding of `to` (0.1 to 0.3 by 0.1 is 3 values).
      const double q = (to - from) / step;
      const double n = std::floor(q + 1e-9 * std::max(1.0, std::abs(q))) + 1;
      if (!(n <= static_cast<double>(kMaxAxisValues)))
        fail(where,
             cat("from ", from, " to ", to, " by ", step, " is ", n, " values: at most ", kMaxAxisValues));
      if (whole && from == std::floor(from) && step == std::floor(step) &&
          std::abs(to) < 9007199254740992.0) {
        std::vector<Json> out;  // whole numbers counted as such: no rounding of large seeds
        for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i)
          out.push_back(static_cast<std::int64_t>(from) + i * static_cast<std::int64_t>(step));
        return out;
      }
      for (int i = 0; i < static_cast<int>(n); ++i) grid.push_back(from + i * step);
    } else {
      const auto count = r_.integer(spec, where, "count", 1, kMaxAxisValues);
      std::string scale = "linear";
      if (spec.contains("scale")) scale = r_.string(spec, where, "scale");
      if (scale != "linear" && scale != "log") fail(where + ".scale", cat(scale, ": expected linear or log"));
      if (scale == "log" && !(from > 0)) fail(where, cat("a log scale needs from > 0, not ", from));
      for (std::int64_t i = 0; i < count; ++i) {
        const double f = count == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(count - 1);
        grid.push_back(scale == "log" ? from * std::pow(to / from, f) : from + f * (to - from));
      }
    }
    // As printed with 12 significant digits (0.3, not 0.30000000000000004) when that is the same
    // number to 1e-9 of it; else as computed.
    std::vector<Json> out;
    for (double v : grid) {
      const double printed = std::strtod(cat(v).c_str(), nullptr);
      out.push_back(std::isfinite(printed) && std::abs(printed - v) <= 1e-9 * std::abs(v) ? printed : v);
    }
    return out;
  }

  std::filesystem::path source_;
  ConfigReader r_;
};

// The bytes of the files a point reads, so that its id changes when they do (but not when the
// tree they sit in moves).
class ContentHashes {
 public:
  std::string of(const std::string& path) {
    auto [it, fresh] = hashes_.try_emplace(path);
    if (fresh) it->second = cat(std::hex, fnv1a(read_text_file(path)));
    return it->second;
  }

 private:
  std::map<std::string, std::string> hashes_;
};

}  // namespace

std::uint64_t fnv1a(std::string_view bytes, std::uint64_t h) {
  for (unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

Grid load_grid(const std::filesystem::path& path, std::size_t max_points) {
  return parse_grid(ConfigReader::load(path), path, max_points);
}

Grid parse_grid(const Json& document, const std::filesystem::path& path, std::size_t max_points) {
  const ConfigReader r(path.filename());
  const GridReader g(path);
  r.header(document, "robian-sweep", 1);
  r.only_keys(document, "", {"comment", "experiment", "axes", "run"});
  Grid grid;
  grid.source = path;
  grid.document = document;
  const auto grid_dir = std::filesystem::absolute(path).parent_path();

  grid.experiment = absolute_from(grid_dir, r.string(document, "", "experiment"));
  Json base;
  try {
    base = ConfigReader::load(grid.experiment);
  } catch (const std::exception& e) {
    g.fail("experiment", e.what());
  }
  const auto base_dir = grid.experiment.parent_path();
  for (const char* key : {"plant", "pushes"})
    if (base.is_object() && base.contains(key) && base[key].is_string())
      base[key] = absolute_from(base_dir, base[key].get<std::string>()).string();

  if (document.contains("run")) {
    const auto& run = r.object(document, "", "run");
    r.only_keys(run, "run", {"trace", "references", "reference_curves", "single_thread"});
    if (run.contains("single_thread")) grid.run.single_thread = r.boolean(run, "run", "single_thread");
    if (run.contains("trace")) grid.run.trace = r.boolean(run, "run", "trace");
    if (run.contains("references")) grid.run.references = r.boolean(run, "run", "references");
    if (run.contains("reference_curves"))
      grid.run.reference_curves = r.boolean(run, "run", "reference_curves");
    if (grid.run.reference_curves && !grid.run.references)
      g.fail("run.reference_curves", "needs references: true");
  }

  // The axes, named ones first in their order, then keys by path in alphabetical order (the JSON
  // object is read sorted); the seed, when given, last of all.
  const Json axes = document.contains("axes") ? r.object(document, "", "axes") : Json::object();
  std::vector<std::string> order;
  for (const auto& named : named_axes())
    if (axes.contains(named.name) && std::string(named.name) != "seed") order.push_back(named.name);
  for (const auto& item : axes.items()) {
    const std::string key = item.key();  // (clang 14 cannot capture a structured binding)
    if (std::any_of(named_axes().begin(), named_axes().end(), [&](const auto& n) { return key == n.name; }))
      continue;
    order.push_back(key);
  }
  if (axes.contains("seed")) order.push_back("seed");

  std::set<std::string> written;  // the experiment keys the axes write, each at most once
  for (const auto& name : order) {
    const std::string where = "axes." + name;
    GridAxis axis;
    axis.name = name;
    bool whole = false;
    const auto named =
        std::find_if(named_axes().begin(), named_axes().end(), [&](const auto& n) { return name == n.name; });
    if (named != named_axes().end()) {
      axis.path = named->path;
      whole = named->whole;
    } else {
      if (name.empty() ||
          name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.") !=
              std::string::npos ||
          name.front() == '.' || name.back() == '.' || name.find("..") != std::string::npos)
        g.fail(where,
               "not an axis name (seed, eta, window, error_mode, learn_seconds, steer_seconds, init, "
               "scenario) nor an experiment key by its path, such as learning.clip_norm");
      axis.path = split_path(name);
      if (axis.path[0] == "format" || axis.path[0] == "version" || axis.path[0] == "comment")
        g.fail(where, "not a setting of the experiment");
      const Json* current = find(base, axis.path);
      whole = current && current->is_number_integer();
    }
    const std::string key = name == "scenario" ? "plant+pushes" : join(axis.path, ".");
    for (const auto& other : written)
      if (other == key || (key == "plant+pushes" && (other == "plant" || other == "pushes")) ||
          (other == "plant+pushes" && (key == "plant" || key == "pushes")) ||
          other.rfind(key + ".", 0) == 0 || key.rfind(other + ".", 0) == 0)
        g.fail(where, cat("sets ", key, ", which another axis sets too (", other, ")"));
    written.insert(key);

    for (auto& v : g.values(where, axes[name], whole)) {
      std::string label = label_of(v);
      if (name == "scenario" || v.is_object()) {
        if (!v.is_object()) g.fail(where, cat(v.dump(), ": expected an object"));
        if (v.contains("name")) {
          if (!v["name"].is_string() || v["name"].get<std::string>().empty())
            g.fail(where, cat(v.dump(), ": its name must be a non-empty string"));
          label = v["name"].get<std::string>();
          v.erase("name");
        } else {
          label = v.dump();
        }
      }
      if (name == "scenario") {
        for (const auto& [k, file] : v.items()) {
          if (k != "plant" && k != "pushes")
            g.fail(where, cat(k, ": a scenario names plant and pushes files only"));
          if (!file.is_string()) g.fail(where, cat(file.dump(), ": expected a file name"));
          file = absolute_from(grid_dir, file.get<std::string>()).string();
        }
        if (v.empty()) g.fail(where, "a scenario names a plant file, a push file or both");
      } else if (axis.path.size() == 1 && (axis.path[0] == "plant" || axis.path[0] == "pushes")) {
        if (!v.is_string()) g.fail(where, cat(v.dump(), ": expected a file name"));
        v = absolute_from(grid_dir, v.get<std::string>()).string();
      }
      axis.values.push_back(std::move(v));
      axis.labels.push_back(std::move(label));
    }
    for (std::size_t i = 0; i < axis.labels.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (axis.labels[i] == axis.labels[j])
          g.fail(where, cat("two values share the label ", axis.labels[i]));
    grid.axes.push_back(std::move(axis));
  }

  double count = 1;
  for (const auto& axis : grid.axes) count *= static_cast<double>(axis.values.size());
  if (count > static_cast<double>(max_points)) g.fail("axes", cat(count, " points: at most ", max_points));

  // The product of the axes, each point checked by the experiment's own reader.
  ContentHashes hashes;
  std::vector<std::size_t> index(grid.axes.size(), 0);
  std::map<std::string, std::size_t> ids;
  for (std::size_t n = 0; n < static_cast<std::size_t>(count); ++n) {
    Point point;
    point.index = index;
    point.experiment = base;
    for (std::size_t a = 0; a < grid.axes.size(); ++a) {
      const GridAxis& axis = grid.axes[a];
      const Json& value = axis.values[index[a]];
      if (axis.name == "scenario") {
        for (const auto& [k, file] : value.items()) point.experiment[k] = file;
        continue;
      }
      Json* at = &point.experiment;
      for (std::size_t i = 0; i + 1 < axis.path.size(); ++i) {
        if (!at->is_object())
          g.fail("axes." + axis.name, cat(join({axis.path.begin(), axis.path.begin() + i}, "."),
                                          " of the experiment is not an object"));
        at = &(*at)[axis.path[i]];
        if (at->is_null()) *at = Json::object();
      }
      if (!at->is_object())
        g.fail("axes." + axis.name, cat(join({axis.path.begin(), axis.path.end() - 1}, "."),
                                        " of the experiment is not an object"));
      if (value.is_null())
        at->erase(axis.path.back());
      else
        (*at)[axis.path.back()] = value;
    }
    const auto labels = point_labels(grid, point);
    auto describe = [&] {
      std::vector<std::string> parts;
      for (std::size_t a = 0; a < grid.axes.size(); ++a)
        parts.push_back(grid.axes[a].name + " = " + labels[a]);
      return parts.empty() ? std::string("the base experiment") : "the point {" + join(parts, ", ") + "}";
    };
    Json identity{{"experiment", point.experiment},
                  {"references", grid.run.references},
                  {"reference_curves", grid.run.reference_curves}};
    try {
      parse_experiment(point.experiment, base_dir / grid.experiment.filename());
      for (const char* key : {"plant", "pushes"})
        identity["experiment"][key] = hashes.of(point.experiment[key].get<std::string>());
    } catch (const std::exception& e) {
      g.fail("axes", cat(describe(), " is refused by the experiment: ", e.what()));
    }
    char id[17];
    std::snprintf(id, sizeof id, "%016llx", static_cast<unsigned long long>(fnv1a(identity.dump())));
    id[0] = 'p';  // a letter first: never read as a number
    point.id = std::string(id, 12);
    if (const auto [it, fresh] = ids.try_emplace(point.id, n); !fresh)
      g.fail("axes", cat(describe(), " runs the same experiment as point ", it->second + 1, " of the grid"));
    grid.points.push_back(std::move(point));
    for (std::size_t a = grid.axes.size(); a-- > 0;) {
      if (++index[a] < grid.axes[a].values.size()) break;
      index[a] = 0;
    }
  }
  return grid;
}

std::vector<std::string> point_labels(const Grid& grid, const Point& point) {
  std::vector<std::string> labels;
  for (std::size_t a = 0; a < grid.axes.size(); ++a) labels.push_back(grid.axes[a].labels[point.index[a]]);
  return labels;
}

}  // namespace robian::sweep
