// One axis of the torso's loop, linearised: the client board (the same code as the ODE torso's,
// plant/client_board.h) on a free mass, the motor inside its limits, integrated as ODE
// integrates it (semi-implicit Euler at the physics step). With the trunk locked the axes are
// decoupled and the sensor force along the axis is exactly  F = m a - P  (eq. 18), so for
// motions inside the stroke, speed and force limits this model is the ODE torso's axis
// (Reflex.LinearLoopMatchesOde in tests/reference/reflex_test.cc). The reflex reference is designed on
// it, and runs it as its internal model.
#pragma once

#include <array>
#include <cmath>
#include <utility>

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

// The push estimate's model, an internal model control's: the three axes' loops stepped with
// the targets the boards applied, their m a summed over the steps since the last clear(). With
// the trunk locked the sensor force is m a - P (eq. 18), so the period's mean force less this
// sum's mean is minus the period's mean push, whatever the controller did. One piece for the
// reflex's PushEstimator (reference/reflex.h) and the balance controller's push inputs
// (runtime/balance_controller.h); each keeps its own clock of periods: the reflex counts the
// lockstep's steps, the controller follows the plant's time across gaps, a link and stand-ups.
// Allocation-free.
class PushModel {
 public:
  explicit PushModel(std::array<LinearAxisLoop, 3> loops) : loops_(std::move(loops)) {}
  // The loops at rest (the sum is kept: clear() it too for a fresh start).
  void reset_loops() {
    for (auto& loop : loops_) loop.reset();
  }
  void set_phase(long long steps) {
    for (auto& loop : loops_) loop.set_phase(steps);
  }
  // One physics step with the targets the boards had; `missed`: their command tick in it was.
  void step(const std::array<double, 3>& target, bool missed) {
    for (int a = 0; a < 3; ++a) {
      if (missed) loops_[a].miss_next_tick();
      sum_[a] += loops_[a].step(target[a]);
    }
    ++steps_;
  }
  const std::array<double, 3>& sum() const { return sum_; }  // m a (N), summed over the steps
  int steps() const { return steps_; }                       // the steps summed
  void clear() {
    sum_ = {};
    steps_ = 0;
  }

 private:
  std::array<LinearAxisLoop, 3> loops_;
  std::array<double, 3> sum_{};
  int steps_ = 0;
};

}  // namespace robian
