// The experiment file: the shipped one loads, its document is kept and set by key path, bad
// values are named by their key before anything runs, and the boards' period follows P's.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "runtime/experiment.h"
#include "runtime/references.h"

namespace robian {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string paper_text() { return slurp(ROBIAN_RESOURCES "/experiments/paper.json"); }

std::string config_error(const std::string& from, const std::string& to) {
  std::string text = paper_text();
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at == std::string::npos) return "";
  text.replace(at, from.size(), to);
  const auto path = std::filesystem::path(ROBIAN_RESOURCES) / "experiments" / "bad-test.json";
  { std::ofstream(path) << text; }
  std::string message;
  try {
    load_experiment(path);
  } catch (const std::exception& e) {
    message = e.what();
  }
  std::filesystem::remove(path);
  return message;
}

TEST(ExperimentFile, ThePaperConfigurationLoads) {
  const ExperimentConfig c = load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
  EXPECT_EQ(c.controller.spec.topology.size(), 14);
  EXPECT_EQ(c.controller.learner.window, 10);
  EXPECT_DOUBLE_EQ(c.controller.learner.eta, 0.001);
  EXPECT_EQ(c.schedule.sensor_per_propagation, 10);
  EXPECT_EQ(c.schedule.propagation_per_learning, 10);
  EXPECT_DOUBLE_EQ(c.learn_s, 120.0);
  // What the plant and the schedule imply is made of them, not stored beside the settings.
  const ControllerConfig k = controller_config(c, c.controller.error_mode);
  EXPECT_NEAR(k.weight_N, 13.0 * 9.81, 1e-9);
  EXPECT_EQ(k.sensor_steps_per_propagation(), 10);
  EXPECT_DOUBLE_EQ(k.spec.dt, 0.01);
  EXPECT_DOUBLE_EQ(k.stroke_m[0], c.torso.actuator[0].stroke_m);
  EXPECT_EQ(k.model_torso.mass, c.torso.mass);
}

// The document it was read from, kept: its files named absolutely, so that it reads the same
// from anywhere; a setting set at a key path, the objects on the way made.
TEST(ExperimentFile, KeepsItsDocumentAndSetsSettingsByKeyPath) {
  const ExperimentConfig c = load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
  EXPECT_EQ(c.document["format"], "robian-experiment");
  EXPECT_EQ(c.document["learning"]["eta"], 0.001);
  const std::filesystem::path plant = c.document["plant"].get<std::string>();
  EXPECT_TRUE(plant.is_absolute());
  EXPECT_EQ(plant.filename(), "robian-torso.json");
  EXPECT_TRUE(std::filesystem::exists(plant));
  const ExperimentConfig again = parse_experiment(c.document, "/nowhere/else.json");
  EXPECT_EQ(again.torso.total_mass(), c.torso.total_mass());
  EXPECT_EQ(again.document, c.document);

  nlohmann::json d = c.document;
  set_setting(d, "learning.eta", 0.5);
  set_setting(d, "error.model.identify_delay", true);  // error.model is not in paper.json
  EXPECT_EQ(d["learning"]["eta"], 0.5);
  EXPECT_EQ(d["learning"]["window"], 10);  // its siblings kept
  EXPECT_EQ(d["error"]["model"]["identify_delay"], true);
  EXPECT_TRUE(parse_experiment(d, c.source).identify_delay);
  for (const char* bad : {"", "learning.", ".eta", "learning..eta", "seed.x", "absent..x", "absent.x."}) {
    nlohmann::json copy = c.document;
    EXPECT_THROW(set_setting(copy, bad, 1), std::invalid_argument) << bad;
    EXPECT_EQ(copy, c.document) << bad << ": changed nothing";
  }
}

TEST(ExperimentFile, BadValuesAreNamedBeforeAnythingRuns) {
  auto has = [](const std::string& message, const std::string& part) {
    EXPECT_NE(message.find(part), std::string::npos) << "message: " << message << "\nexpected: " << part;
  };
  has(config_error("\"eta\": 0.001", "\"eta\": 0"), "learning.eta: 0");
  has(config_error("\"eta\": 0.001", "\"eta\": -1"), "learning.eta: -1");
  has(config_error("\"window\": 10", "\"window\": 0"), "learning.window: 0");
  has(config_error("\"window\": 10", "\"window\": 500"), "larger than the history");
  has(config_error("\"propagation_s\": 0.01", "\"propagation_s\": 0.0105"),
      "periods.propagation_s: 0.0105: not a whole multiple of the sensor period");
  has(config_error("\"learning_s\": 0.1", "\"learning_s\": 0.015"),
      "periods.learning_s: 0.015: not a whole multiple of the propagation period");
  has(config_error("\"stages\"", "\"stagse\""), "stagse: unknown key");
  has(config_error("\"mode\": \"paper\"", "\"mode\": \"magic\""), "unknown error mode \"magic\"");
  has(config_error("\"topology\": [6, 5, 3]", "\"topology\": [4, 5, 3]"), "network.topology");
  has(config_error("\"topology\": [6, 5, 3]", "\"topology\": [6, 4294967301, 3]"), "network.topology");
  has(config_error("\"topology\": [6, 5, 3]", "\"topology\": [6, 18446744073709551615, 3]"),
      "network.topology");
  has(config_error("\"plant\": \"../plant/robian-torso.json\"", "\"plant\": \"../plant/none.json\""),
      "none.json");
  has(config_error("\"steer_s\": 60.0", "\"steer_s\": -3"), "stages.steer_s: -3");
  // The reflex reference's class.
  has(config_error("\"memory_s\": 0.5", "\"memory_s\": -1"), "reflex.memory_s: -1");
  has(config_error("\"memory_s\": 0.5", "\"memory_s\": \"long\""), "reflex.memory_s");
  has(config_error("\"impulse_levels_Ns\": [0.25, 0.5, 1.0]", "\"impulse_levels_Ns\": [0.25, 0]"),
      "reflex.impulse_levels_Ns[1]: 0: must be a number > 0");
  has(config_error("\"impulse_levels_Ns\": [0.25, 0.5, 1.0]", "\"impulse_levels_Ns\": 0.5"),
      "reflex.impulse_levels_Ns: 0.5: expected a list");
  has(config_error("\"impulse_window_s\": 0.5", "\"impulse_window_s\": 0.001"),
      "reflex.impulse_window_s: 0.001");
  has(config_error("\"impulse_window_s\": 0.5", "\"impulse_windows\": 0.5"),
      "reflex.impulse_windows: unknown key");
}

// steer_pushes: the steering stage's kind of schedule, drawn with the steering's seed; a bad one
// is refused by its key, as pushes is.
TEST(ExperimentFile, SteeringDrawsFromItsOwnScheduleWhenTheFileNamesOne) {
  const ExperimentConfig plain = load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
  EXPECT_FALSE(plain.steer_pushes.has_value());
  EXPECT_EQ(steering_schedule(plain).phases.size(), plain.pushes.phases.size());

  nlohmann::json d = plain.document;
  set_setting(d, "steer_pushes", ROBIAN_RESOURCES "/pushes/biped-toppling.json");
  ExperimentConfig c = parse_experiment(d, plain.source);
  ASSERT_TRUE(c.steer_pushes.has_value());
  const PushScheduleConfig steering = steering_schedule(c);
  ASSERT_EQ(steering.phases.size(), 2u);
  EXPECT_DOUBLE_EQ(steering.phases[0].amplitude_N[1], 55.0);
  EXPECT_EQ(steering.seed, c.seed + 1);
  EXPECT_DOUBLE_EQ(steering.length_s, c.steer_s);
  EXPECT_EQ(learning_schedule(c).phases.size(), 3u);  // learning keeps the file's pushes
  c.reseed(7);
  EXPECT_EQ(steering_schedule(c).seed, 8u);
  const std::filesystem::path named = c.document["steer_pushes"].get<std::string>();
  EXPECT_TRUE(named.is_absolute());
  set_setting(d, "steer_pushes", nullptr);  // null: the learning stage's kind again
  EXPECT_FALSE(parse_experiment(d, plain.source).steer_pushes.has_value());

  auto refused = [&](const nlohmann::json& value) {
    nlohmann::json bad = plain.document;
    set_setting(bad, "steer_pushes", value);
    try {
      parse_experiment(bad, plain.source);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refused("no-such-pushes.json").find("steer_pushes (no-such-pushes.json)"), std::string::npos)
      << refused("no-such-pushes.json");
  EXPECT_NE(refused(3).find("steer_pushes"), std::string::npos) << refused(3);
  EXPECT_NE(refused("../plant/robian-torso.json").find("steer_pushes"), std::string::npos);
}

TEST(ExperimentFile, TheBoardsTakeOneTargetPerPropagationPeriod) {
  ExperimentConfig c = load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
  EXPECT_EQ(c.torso.command_path, CommandPath::kInterpolate);
  c.schedule.sensor_per_propagation = 5;
  EXPECT_DOUBLE_EQ(experiment_torso(c).command_period_s, 0.005);
  EXPECT_EQ(experiment_torso(c).sensor.seed, c.seed);
}

}  // namespace
}  // namespace robian

namespace robian {
namespace {

// The sensitivity mode's model against the simulated torso itself: a 1 mm target pulse held
// for one propagation period, and the period-mean force of that period and the next five.

}  // namespace
}  // namespace robian
