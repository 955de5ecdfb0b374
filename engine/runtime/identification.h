// The loop's command delay identified from the plant's own response (issue 26, item 5): while the
// robot stands, the controller commands a small known excitation instead of its network's output
// (BalanceController::set_excitation), and the delay d is the one for which the loop model, the
// torso file's linear loop with a d-step command delay, driven by the same targets, best predicts
// the encoders the plant reported (least squares over every propagation step). Over a link, d
// holds the link's delivery, the board's own step and the phase of its command tick: what the
// controller's model must know (docs/experiment.md, "Identification").
#pragma once

#include <vector>

#include "engine/telemetry/telemetry.h"
#include "plant/torso_config.h"

namespace robian {

struct IdentifiedDelay {
  int steps = 0;  // physics steps
  double delay_s = 0.0;
  double fit_rms_m = 0.0;         // the best model's RMS encoder error
  double zero_delay_rms_m = 0.0;  // the same with no delay, for comparison
  std::size_t samples = 0;        // propagation steps used
};

// `model` is the controller's loop torso (its command period the propagation period); `samples`
// the stand stage's, in order; `steps_per_propagation` physics steps each. Candidates 0 to
// max_steps. Throws std::invalid_argument when there are fewer than 20 consecutive samples.
IdentifiedDelay identify_command_delay(const TorsoConfig& model, int steps_per_propagation,
                                       const std::vector<StepSample>& samples, int max_steps);

// The excitation's value at propagation step `step` (a fraction of the stroke, per axis): a
// pseudo-random square wave of +-amplitude that may switch every 10 steps, different per axis.
std::array<double, 3> excitation(std::uint64_t step, double amplitude);

}  // namespace robian
