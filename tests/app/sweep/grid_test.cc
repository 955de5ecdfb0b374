// Sweep grids (app/sweep/grid.h): expansion, ranges, the canonical order, point ids, and every
// way a grid file can be wrong, refused before anything runs with the file, the axis and the value.
#include "app/sweep/grid.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "app/sweep/results.h"
#include "engine/network_file.h"

namespace robian::sweep {
namespace {

namespace fs = std::filesystem;

class SweepGrid : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("robian-grid-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A grid over resources/experiments/paper-small.json with these axes (and extra top-level text).
  fs::path write(const std::string& axes, const std::string& extra = "") const {
    const fs::path path = dir_ / "grid.json";
    std::ofstream(path) << R"({"format": "robian-sweep", "version": 1, "experiment": ")" << ROBIAN_RESOURCES
                        << R"(/experiments/paper-small.json", "axes": )" << axes << extra << "}";
    return path;
  }
  // The message load_grid throws, or "" if it accepts the grid.
  std::string refusal(const std::string& axes, const std::string& extra = "") const {
    try {
      load_grid(write(axes, extra));
    } catch (const FileError& e) {
      return e.what();
    }
    return "";
  }

  fs::path dir_;
};

TEST_F(SweepGrid, ExpandsTheProductInTheCanonicalOrderSeedFastest) {
  const Grid g = load_grid(write(R"({"seed": [1, 2, 3], "eta": [0.001, 0.002], "window": [5, 10]})"));
  ASSERT_EQ(g.axes.size(), 3u);
  EXPECT_EQ(g.axes[0].name, "window");
  EXPECT_EQ(g.axes[1].name, "eta");
  EXPECT_EQ(g.axes[2].name, "seed");
  ASSERT_EQ(g.points.size(), 12u);
  EXPECT_EQ(point_labels(g, g.points[0]), (std::vector<std::string>{"5", "0.001", "1"}));
  EXPECT_EQ(point_labels(g, g.points[1]), (std::vector<std::string>{"5", "0.001", "2"}));
  EXPECT_EQ(point_labels(g, g.points[11]), (std::vector<std::string>{"10", "0.002", "3"}));
  // Each point is the whole experiment with the axes' keys set.
  EXPECT_EQ(g.points[11].experiment["learning"]["window"], 10);
  EXPECT_EQ(g.points[11].experiment["learning"]["eta"], 0.002);
  EXPECT_EQ(g.points[11].experiment["seed"], 3);
  EXPECT_EQ(g.points[11].experiment["stages"]["learn_s"], 120.0);  // untouched keys stay
  // Its files are named absolutely, so that it runs from its own directory.
  EXPECT_TRUE(fs::path(g.points[0].experiment["plant"].get<std::string>()).is_absolute());
  EXPECT_TRUE(fs::exists(g.points[0].experiment["pushes"].get<std::string>()));
}

TEST_F(SweepGrid, RangesByStepAndByCountOnLinearAndLogScales) {
  const Grid g = load_grid(write(R"({"window": {"from": 10, "to": 50, "step": 20},
      "eta": {"from": 0.0001, "to": 0.01, "count": 3, "scale": "log"},
      "learning.clip_norm": {"from": 0, "to": 1, "count": 3}})"));
  ASSERT_EQ(g.axes.size(), 3u);
  EXPECT_EQ(g.axes[0].labels, (std::vector<std::string>{"10", "30", "50"}));
  EXPECT_EQ(g.axes[1].labels, (std::vector<std::string>{"0.0001", "0.001", "0.01"}));
  EXPECT_EQ(g.axes[2].name, "learning.clip_norm");
  EXPECT_EQ(g.axes[2].labels, (std::vector<std::string>{"0", "0.5", "1"}));
  EXPECT_TRUE(g.axes[0].values[1].is_number_integer());  // W_T is a whole number in the experiment
  EXPECT_EQ(g.points.size(), 27u);
}

TEST_F(SweepGrid, RangesKeepTheirEndsAndWholeNumbersExactly) {
  const Grid g = load_grid(write(R"({"learning.clip_norm": {"from": 0.1, "to": 0.3, "step": 0.1},
      "stages.stand_s": {"from": 99999.1, "to": 99999.4, "step": 0.1},
      "seed": {"from": 1234567890123, "to": 1234567890143, "step": 10}})"));
  ASSERT_EQ(g.axes.size(), 3u);
  EXPECT_EQ(g.axes[0].labels, (std::vector<std::string>{"0.1", "0.2", "0.3"}));
  EXPECT_EQ(g.axes[1].labels.size(), 4u) << "the last value is within rounding of `to`";
  EXPECT_EQ(g.axes[2].labels, (std::vector<std::string>{"1234567890123", "1234567890133", "1234567890143"}));
  EXPECT_EQ(g.points[0].experiment["seed"].get<std::int64_t>(), 1234567890123);
  EXPECT_EQ(g.points[0].id[0], 'p');  // ids never read as numbers
}

TEST_F(SweepGrid, ScenarioInitAndErrorModeAxes) {
  const std::string res = ROBIAN_RESOURCES;
  const Grid g = load_grid(write(R"({"error_mode": ["paper", "sensitivity"],
      "init": [{"name": "scaled", "rule": "scaled", "gain": 1.0, "bias": [0, 0], "tau_max_s": 1.0},
               {"weights": [-1, 1], "bias": [-1, 1], "tau_max_s": 1.0}],
      "scenario": [{"name": "default", "plant": ")" +
                                 res + R"(/plant/robian-torso.json", "pushes": ")" + res +
                                 R"(/pushes/paper-learning.json"}, {"name": "small-pushes", "pushes": ")" +
                                 res + R"(/pushes/paper-learning-small.json"}]})"));
  ASSERT_EQ(g.axes.size(), 3u);
  EXPECT_EQ(g.axes[0].name, "scenario");
  EXPECT_EQ(g.axes[1].name, "init");
  EXPECT_EQ(g.axes[2].name, "error_mode");
  EXPECT_EQ(g.axes[0].labels, (std::vector<std::string>{"default", "small-pushes"}));
  EXPECT_EQ(g.axes[1].labels[0], "scaled");
  EXPECT_EQ(g.axes[1].labels[1], R"({"bias":[-1,1],"tau_max_s":1.0,"weights":[-1,1]})");  // no name: its JSON
  ASSERT_EQ(g.points.size(), 8u);
  const Json& first = g.points[0].experiment;
  EXPECT_EQ(first["plant"], res + "/plant/robian-torso.json");
  EXPECT_EQ(first["network"]["init"]["rule"], "scaled");
  EXPECT_FALSE(first["network"]["init"].contains("name"));  // a label, not a key of the experiment
  EXPECT_EQ(first["error"]["mode"], "paper");
  // A scenario that names only the pushes keeps the base experiment's torso.
  EXPECT_NE(g.points[7].experiment["plant"].get<std::string>().find("robian-torso-small.json"),
            std::string::npos);
  EXPECT_EQ(g.points[7].experiment["error"]["mode"], "sensitivity");
}

TEST_F(SweepGrid, PointIdsAreStableAndFollowWhatDecidesTheResult) {
  const std::string axes = R"({"seed": [1, 2]})";
  const Grid a = load_grid(write(axes));
  const Grid b = load_grid(write(axes));
  EXPECT_EQ(a.points[0].id, b.points[0].id);
  EXPECT_NE(a.points[0].id, a.points[1].id);
  EXPECT_EQ(a.points[0].id.size(), 12u);
  // The run settings are part of a point: with references off its result differs.
  const Grid c = load_grid(write(axes, R"(, "run": {"references": false})"));
  EXPECT_NE(a.points[0].id, c.points[0].id);
  // Keeping the trace does not change the result.
  const Grid d = load_grid(write(axes, R"(, "run": {"trace": false})"));
  EXPECT_EQ(a.points[0].id, d.points[0].id);
}

TEST_F(SweepGrid, ThePointIdFollowsTheContentOfTheFilesItReadsNotTheirPlace) {
  const fs::path pushes = dir_ / "pushes.json";
  fs::copy_file(fs::path(ROBIAN_RESOURCES) / "pushes/paper-learning-small.json", pushes);
  const std::string axes = R"({"scenario": [{"name": "mine", "pushes": "pushes.json"}]})";
  const std::string first = load_grid(write(axes)).points[0].id;
  const fs::path moved = dir_ / "moved";
  fs::create_directories(moved);
  fs::copy_file(pushes, moved / "pushes.json");
  const std::string there =
      load_grid(write(R"({"scenario": [{"name": "mine", "pushes": "moved/pushes.json"}]})")).points[0].id;
  EXPECT_EQ(first, there);
  std::ofstream(moved / "pushes.json", std::ios::app) << "\n";  // one more byte: another experiment
  const std::string changed =
      load_grid(write(R"({"scenario": [{"name": "mine", "pushes": "moved/pushes.json"}]})")).points[0].id;
  EXPECT_NE(first, changed);
}

TEST_F(SweepGrid, NoAxesIsTheBaseExperimentAlone) {
  const Grid g = load_grid(write("{}"));
  ASSERT_EQ(g.points.size(), 1u);
  EXPECT_TRUE(g.axes.empty());
}

TEST_F(SweepGrid, RefusesBadGridsNamingTheFileTheAxisAndTheValue) {
  struct Case {
    std::string axes, extra, expected;
  };
  const std::vector<Case> cases{
      {R"({"eta": []})", "", "grid.json: axes.eta: an empty list"},
      {R"({"eta": [0.1, 0.1]})", "", "axes.eta: 0.1: given twice"},
      {R"({"eta": 0.1})", "", "axes.eta: 0.1: expected a list of values or a range"},
      {R"({"window": [500]})", "", "window = 500"},  // the experiment's own check, with the point
      {R"({"window": [500]})", "", "larger than the history (max_window = 100)"},
      {R"({"window": [10.5]})", "", "axes.window: 10.5: not a whole number"},
      {R"({"seed": [-1]})", "", "seed = -1"},
      {R"({"eta": [2000]})", "", "learning.eta"},
      {R"({"error_mode": ["gradient"]})", "", "error_mode = gradient"},
      {R"({"learning.etta": [0.1]})", "", "learning.etta = 0.1"},
      {R"({"learning..eta": [0.1]})", "", "axes.learning..eta: not an axis name"},
      {R"({"format": ["x"]})", "", "axes.format: not a setting of the experiment"},
      {R"({"eta": [0.1], "learning.eta": [0.2]})", "", "sets learning.eta, which another axis sets too"},
      {R"({"learning": [{}], "eta": [0.1]})", "", "which another axis sets too"},
      {R"({"eta": {"from": 1, "to": 0.1, "count": 3}})", "", "axes.eta: from 1 is above to 0.1"},
      {R"({"eta": {"from": 0.1, "to": 1, "count": 3, "step": 0.1}})", "",
       "give exactly one of step and count"},
      {R"({"eta": {"from": 0.1, "to": 1}})", "", "give exactly one of step and count"},
      {R"({"eta": {"from": 0, "to": 1, "count": 3, "scale": "log"}})", "", "a log scale needs from > 0"},
      {R"({"eta": {"from": 0.1, "to": 1, "count": 3, "scale": "cubic"}})", "",
       "cubic: expected linear or log"},
      {R"({"eta": {"from": 0, "to": 1, "step": 1e-9}})", "", "at most 10000"},
      {R"({"eta": {"from": 0.1, "to": 1, "count": 0}})", "", "count"},
      {R"({"eta": {"from": 0.1, "to": 1, "count": 3, "by": 2}})", "", "by"},
      {R"({"seed": {"from": 0, "to": 9999, "step": 1}, "eta": {"from": 0.001, "to": 0.1, "count": 11}})", "",
       "110000 points: at most 100000"},
      {R"({"scenario": [{"name": "x", "torso": "a.json"}]})", "",
       "torso: a scenario names plant and pushes files only"},
      {R"({"scenario": [{"name": "x", "pushes": "a.json"}, {"name": "x", "plant": "b.json"}]})", "",
       "two values share the label x"},
      {R"({"scenario": [{"plant": "missing.json"}]})", "", "missing.json"},
      {R"({"scenario": ["small"]})", "", "\"small\": expected an object"},
      {R"({"eta": [0.1]})", R"(, "run": {"trace": 1})", "run.trace"},
      {R"({"eta": [0.1]})", R"(, "run": {"traces": true})", "traces"},
      {R"({"eta": [0.1]})", R"(, "run": {"references": false, "reference_curves": true})",
       "needs references"},
      {R"({"eta": [0.1]})", R"(, "sweep": 1)", "sweep"},
  };
  for (const auto& c : cases) {
    const std::string message = refusal(c.axes, c.extra);
    EXPECT_NE(message.find(c.expected), std::string::npos)
        << "axes " << c.axes << c.extra << "\n  expected: " << c.expected << "\n  got: " << message;
    EXPECT_NE(message.find("grid.json"), std::string::npos) << message;
  }
}

TEST_F(SweepGrid, RefusesAMissingOrBadBaseExperimentAndBadFiles) {
  const fs::path path = dir_ / "grid.json";
  std::ofstream(path)
      << R"({"format": "robian-sweep", "version": 1, "experiment": "nowhere.json", "axes": {}})";
  try {
    load_grid(path);
    FAIL() << "accepted a missing experiment";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("grid.json: experiment: "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("nowhere.json"), std::string::npos) << e.what();
  }
  std::ofstream(path) << R"({"format": "robian-sweep", "version": 2, "experiment": "x.json"})";
  EXPECT_THROW(load_grid(path), FileError);
  std::ofstream(path)
      << R"({"format": "robian-sweep", "version": 1, "experiment": "x.json", "axes": {"eta": [1)";
  EXPECT_THROW(load_grid(path), FileError);
  EXPECT_THROW(load_grid(dir_ / "absent.json"), FileError);
  EXPECT_THROW(load_grid(dir_), FileError);  // a directory is not a file
}

TEST(SweepCsv, QuotesOnlyWhatNeedsIt) {
  EXPECT_EQ(csv_field("0.25"), "0.25");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("say \"no\""), "\"say \"\"no\"\"\"");
  EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
}

}  // namespace
}  // namespace robian::sweep
