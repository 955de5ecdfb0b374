// A sweep grid (docs/sweeps.md): a base experiment and the axes to vary, expanded into points,
// each a whole experiment document that `robian run` reads from the point's own directory.
//
//   {"format": "robian-sweep", "version": 1, "experiment": "../experiments/paper-small.json",
//    "axes": {"seed": [1, 2], "eta": {"from": 1e-4, "to": 1e-2, "count": 3, "scale": "log"}},
//    "run": {"trace": false}}
//
// Every point is checked by the experiment's own reader before anything runs, so a value the
// experiment refuses is an error naming the grid file, the axis and the value.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace robian::sweep {

using Json = nlohmann::json;

// One axis: the experiment key it sets (a path of object keys, "learning.eta") and its values.
struct GridAxis {
  std::string name;                 // as in the grid: "eta", "scenario", "learning.clip_norm"
  std::vector<std::string> path;    // where in the experiment it writes; empty for "scenario"
  std::vector<Json> values;         // as they go into the experiment (paths made absolute)
  std::vector<std::string> labels;  // as results.csv shows them
};

// What every point's `robian run` is asked for beyond its experiment file.
struct RunSettings {
  bool trace = true;              // keep trace.csv
  bool references = true;         // none, reflex and oracle beside the learned controller
  bool reference_curves = false;  // and on the learning schedule
  bool single_thread = true;      // the references after the learned controller: one core per point
};

struct Point {
  std::string id;                  // a hash of everything that decides its result
  std::vector<std::size_t> index;  // the value of each axis, in Grid::axes order
  Json experiment;                 // the whole experiment document it runs
};

struct Grid {
  std::filesystem::path source;      // the grid file
  std::filesystem::path experiment;  // the base experiment file
  Json document;                     // the grid file as read
  std::vector<GridAxis> axes;        // in the canonical order (see docs/sweeps.md)
  RunSettings run;
  std::vector<Point> points;  // the product of the axes, the last axis varying fastest
};

constexpr std::size_t kMaxAxisValues = 10000;
constexpr std::size_t kMaxPoints = 100000;

// Reads, expands and checks a grid file; throws FileError naming the grid file, the axis and the
// value for anything wrong, including a point the experiment's reader refuses.
Grid load_grid(const std::filesystem::path& path, std::size_t max_points = kMaxPoints);

// The same for a grid document already parsed; relative file names are read from `path`'s
// directory.
Grid parse_grid(const Json& document, const std::filesystem::path& path, std::size_t max_points = kMaxPoints);

// The label of each axis's value at the point, in Grid::axes order.
std::vector<std::string> point_labels(const Grid& grid, const Point& point);

// FNV-1a, 64 bits: stable across builds and machines (std::hash is not).
std::uint64_t fnv1a(std::string_view bytes, std::uint64_t h = 0xcbf29ce484222325ull);

}  // namespace robian::sweep
