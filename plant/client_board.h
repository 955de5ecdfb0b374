// One client board of the robot (§5, Fig. 8): the command path that turns the streamed
// targets into a reference, and the local position loop, a PD on the motor force,
//   F = m (w^2 (r - x) + 2 zeta w (v_ff - v))  (+ m g on Y: the board holds its mass's weight).
// The ODE torso runs it against the simulated mass, and the linearised loop of the reference
// controllers (plant/linear_loop.h) against a model of it: the same code in both.
// Allocation-free, no throw.
#pragma once

#include "plant/torso_config.h"

namespace robian {

class ClientBoard {
 public:
  ClientBoard() = default;
  ClientBoard(const TorsoConfig& torso, int axis)
      : path_(torso.command_path),
        steps_(torso.steps_per_command()),
        period_(steps_ * torso.step_s),
        mass_(torso.mass[axis]),
        omega_(torso.actuator[axis].omega()),
        damping_(torso.actuator[axis].damping),
        carried_(axis == 1 ? torso.mass[axis] * torso.gravity : 0.0) {}

  void reset() { from_ = to_ = 0.0, phase_ = 0; }

  // The PD's force command for one physics step that starts with the mass at (x, v) and
  // `target` the newest target received; advances the command path by that step.
  double force(double target, double x, double v) {
    double r = target, v_ff = 0.0;
    if (path_ == CommandPath::kInterpolate) {
      if (phase_ == 0) from_ = to_, to_ = target;  // the board's command tick
      r = from_ + (to_ - from_) * phase_ / steps_;
      v_ff = (to_ - from_) / period_;
      phase_ = (phase_ + 1) % steps_;
    }
    return mass_ * (omega_ * omega_ * (r - x) + 2.0 * damping_ * omega_ * (v_ff - v)) + carried_;
  }
  double carried() const { return carried_; }

 private:
  CommandPath path_ = CommandPath::kHold;
  int steps_ = 1;
  double period_ = 0.01, mass_ = 1.0, omega_ = 1.0, damping_ = 1.0, carried_ = 0.0;
  double from_ = 0.0, to_ = 0.0;  // the reference's line over the current command period
  int phase_ = 0;                 // physics steps since the last command tick
};

}  // namespace robian
