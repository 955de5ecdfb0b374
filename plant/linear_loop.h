// One axis of the torso's loop, linearised: the client board (the same code as the ODE torso's,
// plant/client_board.h) on a free mass, the motor inside its limits, integrated as ODE
// integrates it (semi-implicit Euler at the physics step). With the trunk locked the axes are
// decoupled and the sensor force along the axis is exactly  F = m a - P  (eq. 18), so for
// motions inside the stroke, speed and force limits this model is the ODE torso's axis
// (Reflex.LinearLoopMatchesOde in tests/reference/reflex_test.cc). The reflex reference is designed on
// it, and runs it as its internal model.
#pragma once

#include <cmath>

#include "plant/client_board.h"
#include "plant/torso_config.h"

namespace robian {

class LinearAxisLoop {
 public:
  // With `limits`, the model also has the motor's torque-speed curve and the stroke's stops
  // (a stop as a dead stop): what a controller's internal model needs to stay with the plant
  // when it saturates. Without, the loop is exactly linear.
  LinearAxisLoop(const TorsoConfig& torso, int axis, bool limits = false)
      : board_(torso, axis),
        actuator_(torso.actuator[axis]),
        mass_(torso.mass[axis]),
        h_(torso.step_s),
        limits_(limits),
        base_gain_(torso.base_mode[axis].gain),
        base_w_(2.0 * 3.141592653589793 * torso.base_mode[axis].frequency_hz),
        base_zeta_(torso.base_mode[axis].damping) {}

  void reset() {
    board_.reset();
    x_ = v_ = 0.0;
    q_ = qd_ = base_force_ = 0.0;
  }
  // One physics step with `target` the newest target. Returns m a over the step: the motor's
  // force less what it carries (the weight on Y), which is the sensor force less the push.
  // position() and velocity() are then the step's end.
  double step(double target) {
    double f = board_.force(target, x_, v_);
    if (limits_) f = actuator_.available_force(f, v_);
    f -= board_.carried();
    v_ += h_ * f / mass_;
    x_ += h_ * v_;
    if (limits_ && std::abs(x_) > actuator_.stroke_m) x_ = std::copysign(actuator_.stroke_m, x_), v_ = 0.0;
    if (base_gain_ == 0.0) return f;
    // The base's mode, driven by the mass's force, integrated as the loop is (TorsoConfig's BaseMode).
    const double q_acc = f - 2.0 * base_zeta_ * base_w_ * qd_ - base_w_ * base_w_ * q_;
    qd_ += h_ * q_acc;
    q_ += h_ * qd_;
    base_force_ = base_gain_ * q_acc;
    return f + base_force_;
  }
  // The base mode's share of the last step's force (0 without one).
  double base_force() const { return base_force_; }
  void set_phase(long long steps) { board_.set_phase(steps); }  // see ClientBoard::set_phase
  void miss_next_tick() { board_.miss_next_tick(); }            // see ClientBoard::miss_next_tick
  double position() const { return x_; }
  double velocity() const { return v_; }
  double carried() const { return board_.carried(); }

 private:
  ClientBoard board_;
  ActuatorConfig actuator_;
  double mass_, h_;
  bool limits_;
  double x_ = 0.0, v_ = 0.0;
  double base_gain_, base_w_, base_zeta_;
  double q_ = 0.0, qd_ = 0.0, base_force_ = 0.0;
};

}  // namespace robian
