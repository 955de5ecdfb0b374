// An experiment's settings (docs/experiment.md, "Configuration"): the experiment file read,
// checked and kept with its document, the settings derived for the controller, and the overrides
// written into the document (with_settings). What runs it: experiment.h; what it reports:
// experiment_report.h.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/ctrnn.h"
#include "plant/biped_config.h"
#include "plant/pushes.h"
#include "plant/torso_config.h"
#include "reference/reflex.h"
#include "runtime/controller_config.h"
#include "runtime/schedulers.h"

namespace robian {

struct ExperimentConfig {
  std::filesystem::path source;  // the file it came from, for messages
  // The experiment file's document this was read from, its plant and pushes named by absolute
  // paths. Every override goes through it (with_settings: the command line's, the workbench's),
  // so that report.json's "experiment" is what ran: `robian run --config` runs it again unchanged.
  nlohmann::json document;
  std::uint64_t seed = 1;  // network, push schedules and sensor noise derive from it
  // Another seed for a config built in code (a file's goes through with_settings): the seed, the
  // push schedules' and, if there is one, the document's.
  void reseed(std::uint64_t s);
  TorsoConfig torso;
  std::optional<LegsConfig> legs;  // the plant file's, if it is a biped's: the torso on its legs
  PushScheduleConfig pushes;       // the learning stage's schedule; steering draws a fresh one
  // The steering stage's kind of schedule, if not the learning stage's (steer_pushes): pushes
  // calibrated to the biped's toppling limit, say. Drawn with the steering's seed all the same.
  std::optional<PushScheduleConfig> steer_pushes;
  ControllerSettings controller;  // the whole ControllerConfig of a run: controller_config()
  InitRanges init;
  Schedule schedule;
  double stand_s = 4.5, learn_s = 120.0, steer_s = 60.0;
  double steer_quiet_s = 1.0;             // before the first steering push
  std::optional<ErrorMode> compare_mode;  // run this mode too, side by side
  double learning_curve_window_s = 10.0;
  ReflexOptions reflex;  // the reflex reference's class (period_s: the propagation period)
  // The controller's loop model (ControllerConfig::model_torso) is the torso's, times these.
  double model_mass_scale = 1.0, model_bandwidth_scale = 1.0;
  // The loop model's command delay (s), instead of the torso file's: a plant behind a link.
  std::optional<double> model_delay_s;
  // Identify the loop model's command delay from the plant's response while it stands
  // (runtime/identification.h): the stand stage commands the excitation, and learning and
  // steering take the delay found. Over a link, what its model must know.
  bool identify_delay = false;
  // ... and each axis's loop bandwidth and moving mass (identification.h): a plant the torso
  // file does not describe (error.model.identify_loop).
  bool identify_loop = false;
  static constexpr double kIdentifyAmplitude = 0.02;  // of each stroke
  static constexpr double kIdentifyMaxDelay_s = 0.03;

  void validate() const;  // throws std::invalid_argument naming the field
};

// The controller's settings for a run of `config` with error mode `mode`: the file's, with what
// the torso and the schedule imply (periods, weight, strokes, the loop model, its error scales).
ControllerConfig controller_config(const ExperimentConfig& config, ErrorMode mode);

// Reads a "robian-experiment" file (docs/experiment.md); the plant and push files it names are
// read relative to it. Throws FileError naming the file, the field and the value.
ExperimentConfig load_experiment(const std::filesystem::path& path);
// The same for a document already parsed (robian sweep checks each point's before it runs):
// `path` names it in errors and its directory is where relative file names are read from.
ExperimentConfig parse_experiment(const nlohmann::json& root, const std::filesystem::path& path);

// Sets the setting at `key_path` ("learning.eta", "stages.learn_s") of an experiment document to
// `value`, making the objects on its way: what an override of the file does to the document.
void set_setting(nlohmann::json& document, std::string_view key_path, nlohmann::json value);

// `base` with `settings` (key path, value) written into its document and the document read again:
// the file's checks and messages for every change (the workbench's fields, its --seed), and a
// document that stays what runs. Throws FileError naming the key, and changes nothing. No
// settings: `base` as it is.
using Settings = std::vector<std::pair<std::string, nlohmann::json>>;
ExperimentConfig with_settings(const ExperimentConfig& base, const Settings& settings);

}  // namespace robian
