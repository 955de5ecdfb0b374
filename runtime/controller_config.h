// The balance controller's settings (ControllerConfig) and the models of the loop derived from
// them: the sensitivity mode's weights, the closed-loop mode's and replay's LoopModel, and the
// axis loop the push estimate runs. The experiment makes one with controller_config()
// (runtime/experiment.h); the controller (balance_controller.h) runs on it.
#pragma once

#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>

#include "engine/ctrnn.h"
#include "engine/loop_model.h"
#include "engine/replay.h"
#include "engine/tdbptt.h"
#include "plant/linear_loop.h"
#include "plant/torso_config.h"

namespace robian {

// How the error e_j on output j is injected (appendix B2 leaves it to the criterion).
enum class ErrorMode {
  // The paper's eq. 4: e_j = gain_j F_axis for the output that drives that axis, the
  // period's mean force, credited to the output that produced it.
  kPaper,
  // Ours: the sensitivity of the period-mean force to the target position through the boards'
  // position loop (docs/experiment.md, "Error injection"): e_j(k) = sum_l s_l F(k + 1 + l),
  // six periods of future forces weighted by the loop's response to that target, so that the
  // learner is told both the push of a target change and the pull-back that follows it.
  kSensitivity,
  // Ours, the closed-loop learning mode (docs/experiment.md, "Closed-loop learning"): no injected
  // error; the window's cost is the measured forces' squares, and the backward pass runs through
  // a model of the loop (closed_loop_model) from each output to the later forces and encoders.
  kClosedLoop,
};
std::string_view to_string(ErrorMode mode);

// What the network's three force inputs are.
enum class ForceInput {
  kMeasured,  // the paper's: the period-mean sensor forces (less the weight: force_less_weight)
  // Ours: the push the forces reveal, F less the model's prediction of what the sent targets
  // did (m a through the boards' loop on model_torso, plant/linear_loop.h): an internal model
  // control estimate, as the reflex reference's (reference/reflex.h). With an exact model it does
  // not depend on the outputs at all, so no gain of the network can make the loop unstable.
  kPushEstimate,
};
std::string_view to_string(ForceInput input);
ForceInput parse_force_input(std::string_view name);  // "measured" or "push_estimate"; throws otherwise
ErrorMode parse_error_mode(std::string_view name);  // "paper", "sensitivity", "closed_loop"; throws otherwise

// What an experiment file sets of the controller (its network, learning and error objects):
// ExperimentConfig holds exactly this, and controller_config() (runtime/experiment_config.h)
// makes the whole ControllerConfig of it and the plant and schedule it runs on.
struct ControllerSettings {
  // The network's topology and activation; its dt is the propagation period, which the reader
  // and controller_config() take from the schedule.
  NetworkSpec spec{Topology{6, 5, 3}, Activation::kTanh, 0.01};
  LearnerSettings learner;
  int max_window = 50;  // capacity of the learner's window (W_T may change up to this)
  ErrorMode error_mode = ErrorMode::kPaper;
  std::array<double, 3> error_gain{1.0, 1.0, 1.0};  // per axis; sign = which way the mass must move
  double force_scale_N = 20.0;                      // inputs and errors are forces divided by this
  // The closed-loop mode's cost on the encoders, beside the forces' (weight 1): keeps the masses
  // near neutral, which the linear model alone has no reason to (a mass's offset costs no force
  // there, but it leaves the stroke on one side and ends in a stop).
  double position_cost = 0.0;
  ForceInput force_input = ForceInput::kMeasured;
  // The fallback guard (docs/experiment.md, "Guards"): over every window of guard_window_s, the
  // measured cost sum F^2 against the model's estimate of what no control would have cost on the
  // same stretch (the push estimate's sum d^2). A window worse than revert_above times that
  // puts back the best parameter set a window has ended with so far, or, when no window was ever
  // within the limit (not even the initial set's), holds the masses at neutral and stops
  // learning until a reset or a load; a window better than every earlier one makes its final
  // set the best. 0 disables the guard.
  double guard_window_s = 0.0;
  double guard_revert_above = 1.0;
  // The trip (docs/experiment.md, "Guards"), in P, on any plant, while learning and while a
  // frozen network steers: over every trip_window_s, per axis, the measured cost sum F^2 against
  // the encoders' estimate of what no control would have cost (eq. 18 with the trunk locked: the
  // period's force less its mass's m a, from the encoders; no model of the loop, its boards or its
  // delay). Above trip_above times that, or than a trip_floor_N RMS floor, P holds the masses at neutral
  // and learning stops, until a reset or a load. 0 disables. The guard above also takes, per axis,
  // the smaller of the two estimates, so that a wrong model cannot hide a bad window from it.
  double trip_window_s = 0.0;
  double trip_above = 10.0;
  double trip_floor_N = 0.5;  // the RMS floor (learning.guard.trip_floor_N)
  // The oscillation watch (OscillationWatch, runtime/controller_parts.h), in P, on any plant,
  // while learning and while a frozen network steers: a trip that needs no push estimate. When the
  // sensor's force has changed by more than oscillation_N RMS from period to period for
  // oscillation_s, P holds the masses for a short probe; if the changes then die, the loop made
  // them, and P holds the masses at neutral as the trip does. 0 disables.
  double oscillation_s = 0.0;
  double oscillation_N = 1.0;
  // The fall trip (docs/experiment.md, "Guards"), on a plant that tells its stance (the biped): a
  // fall while the masses moved at the network's command is a trip, the watch's kind of answer:
  // while learning with the guard on, its best set back or a hold; otherwise a hold at neutral.
  // The robot stands up held: a network it fell under does not steer it again until a reset or a
  // load (or, while learning, a retry).
  bool fall_trip = false;
  // A hold is not the end (docs/experiment.md, "Guards"), with replay: while the guard or a trip
  // holds the masses during learning, replay goes on learning from the pushes the held robot
  // meets (its push estimate is then exact), and after retry_s of holding the learner lifts the
  // hold with the set it has, which the guard and the watches judge afresh. 0: a hold lasts until
  // a reset or a load.
  double retry_s = 0.0;
  // The learner's running average of its parameter sets over about this many updates (a mean
  // over the first ones, then exponential; Polyak averaging), for freezing: the last set carries
  // the noise of its last few windows, the average much less of it. 0: no average.
  double average_updates = 0.0;
  // Learning in imagination (engine/replay.h, docs/experiment.md "Replay"): stored pushes
  // replayed through the loop model with the current network, in the learning task. Needs the
  // closed-loop mode and the push estimate as the force inputs.
  std::optional<ReplaySettings> replay;
};

// The controller's whole configuration: its settings, and what the plant and the schedule imply.
struct ControllerConfig : ControllerSettings {
  double weight_N = 127.53;  // taken off F_Y (§6.2: "to weight the value for the Y-axis"), along up
  std::array<double, 3> stroke_m{0.08, 0.04, 0.08};  // output y in [-1, 1] -> target y * stroke
  // The torso the sensitivity and closed-loop modes take as their model of the loop: masses,
  // the boards' command path and position loop, the physics step. A model, so it may differ
  // from the plant (an experiment's "model" scales it).
  TorsoConfig model_torso;
  // The sensor periods in a propagation period: the schedule's ratio, which lives there alone; the
  // controller knows it as its period over its model's physics step (the plant's, the sensor's).
  int sensor_steps_per_propagation() const {
    return static_cast<int>(std::lround(spec.dt / model_torso.step_s));
  }

  // Throws std::invalid_argument naming the field.
  void validate() const;
};

// The sensitivity mode's weights s_0..s_5: the response of the period-mean force to a unit
// target held for one propagation period, in that period and the five after, through the
// boards' linear position loop, scaled to s_0 = 1.
std::array<double, 6> loop_sensitivity(const ControllerConfig& config);

// The closed-loop mode's model (engine/loop_model.h): per axis, the response of the period-mean
// force and of the encoder to the output held for one period, through the boards' linearised
// loop (plant/linear_loop.h) on model_torso, in the network's units (forces / force_scale_N,
// positions / stroke), until it has died out (at most 2 s); the cost weighs the three forces.
LoopModel closed_loop_model(const ControllerConfig& config);
// Replay's model: closed_loop_model's, with the stroke penalty of config.replay on the encoder
// inputs (beyond limit_fraction of the stroke).
LoopModel replay_model(const ControllerConfig& config);

// The controller's model of one axis's loop, as the push estimate steps it (with the motor's
// limits and the stops, to stay with the plant when it saturates), the boards' command tick at
// the propagation period.
LinearAxisLoop push_estimate_loop(const ControllerConfig& config, int axis);

}  // namespace robian
