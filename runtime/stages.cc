#include "runtime/stages.h"

#include "runtime/experiment_config.h"

namespace robian {

StagePlan::StagePlan(const ExperimentConfig& config)
    : StagePlan(config.stand_s, config.learn_s, config.steer_s) {}

double StagePlan::length(Stage s) const {
  switch (s) {
    case Stage::kStand:
      return stand_s_;
    case Stage::kLearn:
      return learn_s_;
    case Stage::kSteer:
      return steer_s_;
    case Stage::kFree:
      break;
  }
  return 0.0;
}

double StagePlan::start(Stage s) const {
  switch (s) {
    case Stage::kLearn:
      return stand_s_;
    case Stage::kSteer:
      return stand_s_ + learn_s_;
    case Stage::kStand:
    case Stage::kFree:
      break;
  }
  return 0.0;
}

Stage StagePlan::at(double t) const {
  if (t < stand_s_) return Stage::kStand;
  if (t < stand_s_ + learn_s_) return Stage::kLearn;
  return Stage::kSteer;
}

std::string_view StagePlan::name(Stage s) {
  switch (s) {
    case Stage::kStand:
      return "stand";
    case Stage::kLearn:
      return "learn";
    case Stage::kSteer:
      return "steer";
    case Stage::kFree:
      break;
  }
  return "free";
}

}  // namespace robian
