// The loop's command delay identified from the plant's own response (issue 26, item 5): while the
// robot stands, the controller commands a small known excitation instead of its network's output
// (BalanceController::set_excitation), and the delay d is the one for which the loop model, the
// torso file's linear loop with a d-step command delay, driven by the same targets, best predicts
// the encoders the plant reported (least squares over every propagation step). Over a link, d
// holds the link's delivery, the board's own step and the phase of its command tick: what the
// controller's model must know (docs/experiment.md, "Identification").
#pragma once

#include <vector>

#include "plant/torso_config.h"
#include "telemetry/telemetry.h"

namespace robian {

struct IdentifiedDelay {
  int steps = 0;  // physics steps
  double delay_s = 0.0;
  double fit_rms_m = 0.0;         // the best model's RMS encoder error
  double zero_delay_rms_m = 0.0;  // the same with no delay, for comparison
  std::size_t samples = 0;        // propagation steps used
  // With the loop too (identify_loop): per axis, the factors on the torso file's loop bandwidth
  // (from target -> encoder, with the delay) and moving mass (from target -> force, by least
  // squares on the period-mean force the model predicts); 1 otherwise.
  bool loop = false;
  std::array<double, 3> bandwidth_scale{1.0, 1.0, 1.0}, mass_scale{1.0, 1.0, 1.0};
  // The identified loop's force error, and the file's loop with the identified delay.
  double force_fit_rms_N = 0.0, file_force_rms_N = 0.0;
  // Per axis, the base's mode (TorsoConfig's BaseMode) where a base that moves explains the
  // force (a robot standing on its soles): gain 0 where it does not, as on a trunk bolted down.
  std::array<BaseMode, 3> base_mode{};
};

// `model` is the controller's loop torso (its command period the propagation period); `samples`
// the stand stage's, in order; `steps_per_propagation` physics steps each. Candidates 0 to
// max_steps. Throws std::invalid_argument when there are fewer than 20 consecutive samples.
// With `loop`, also each axis's bandwidth factor, among kBandwidthScales, jointly with the delay
// (the delay shared by the axes), then each axis's mass factor, clamped to [0.25, 4], jointly
// with a base mode (its frequency and damping on the grid of kBaseFrequencyLow_hz to kBaseFrequencyHigh_hz by
// kBaseFrequencyStep_hz x kBaseDampings, its gain by least squares), kept where the force left unexplained
// without it is above kBaseMinResidual_N and the mode removes at least kBaseMinGain of its square.
IdentifiedDelay identify_command_delay(const TorsoConfig& model, int steps_per_propagation,
                                       const std::vector<StepSample>& samples, int max_steps,
                                       bool loop = false);
inline constexpr double kBaseMinResidual_N = 0.15, kBaseMinGain = 0.25, kBaseMaxGain = 10.0;
inline constexpr std::array<double, 8> kBaseDampings = {0.03, 0.05, 0.08, 0.12, 0.18, 0.25, 0.35, 0.5};
inline constexpr double kBaseFrequencyLow_hz = 1.0, kBaseFrequencyHigh_hz = 20.0,
                        kBaseFrequencyStep_hz = 0.25;
inline constexpr std::array<double, 19> kBandwidthScales = {
    0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.8, 2.0};

// The excitation's value at propagation step `step` (a fraction of the stroke, per axis): a
// pseudo-random square wave of +-amplitude that may switch every 10 steps, different per axis.
std::array<double, 3> excitation(std::uint64_t step, double amplitude);

}  // namespace robian
