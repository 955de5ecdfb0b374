// The experiment's stages (§6): standing still with learning off, the learning stage, then
// steering with the network frozen. One object says how long each lasts, which one a time of
// the run is in, what the controller does in it and what it is called; robian run runs the
// stages one after the other (run_experiment), the workbench's session switches them on the
// engine's clock as the plant's time crosses them (EngineSession::start_experiment), and both
// write the same stage numbers into their traces.
#pragma once

#include <string_view>

namespace robian {

struct ExperimentConfig;

// The numbers are the trace's stage column (docs/experiment.md).
enum class Stage { kFree = -1, kStand = 0, kLearn = 1, kSteer = 2 };

class StagePlan {
 public:
  explicit StagePlan(const ExperimentConfig& config);
  StagePlan(double stand_s, double learn_s, double steer_s)
      : stand_s_(stand_s), learn_s_(learn_s), steer_s_(steer_s) {}

  double length(Stage s) const;  // s; 0 for kFree
  double start(Stage s) const;   // from the run's start, s
  // The stage at time t of the run: kStand until stand_s, kLearn until stand_s + learn_s,
  // kSteer after (a live session steers for as long as it runs).
  Stage at(double t) const;
  static bool learning(Stage s) { return s == Stage::kLearn; }
  static std::string_view name(Stage s);  // "stand", "learn", "steer", "free"

 private:
  double stand_s_ = 0.0, learn_s_ = 0.0, steer_s_ = 0.0;
};

}  // namespace robian
