// One client board of the robot (§5, Fig. 8): the command path that turns the streamed
// targets into a reference r (with its velocity v_ff and acceleration a_ff fed forward), and
// the local position loop, a PD on the motor force,
//   F = m (a_ff + w^2 (r - x) + 2 zeta w (v_ff - v))  (+ m g on Y: the board holds its weight).
// The ODE torso runs it against the simulated mass, and the linearised loop of the reference
// controllers (plant/linear_loop.h) against a model of it: the same code in both.
// Allocation-free, no throw.
#pragma once

#include <algorithm>
#include <array>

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
        carried_(axis == 1 ? torso.mass[axis] * torso.gravity : 0.0),
        delay_(std::clamp(torso.command_delay_steps(), 0, TorsoConfig::kMaxCommandDelaySteps)),
        extrapolate_(torso.extrapolate_missed_ticks) {}

  void reset() {
    u0_ = u1_ = u2_ = 0.0, phase_ = 0, delay_line_.fill(0.0), head_ = 0;
    missing_ = tick_missed_ = extrapolated_ = false;
  }
  // The board's next command tick finds no new target (a late command). With
  // TorsoConfig::extrapolate_missed_ticks that tick continues the last line one period, and the
  // next missed tick in a row stops it where it is (a client gone silent must not send the masses
  // on); otherwise it takes the target it has, the one before.
  void miss_next_tick() { missing_ = true; }
  // The last force() step held a command tick that found no new target.
  bool tick_missed() const { return tick_missed_; }

  // The PD's force command for one physics step that starts with the mass at (x, v) and
  // `sent` the newest target sent; the board sees it command_delay_s later. Advances the command
  // path by that step.
  double force(double sent, double x, double v) {
    const double target = delayed(sent);
    double r = target, v_ff = 0.0, a_ff = 0.0;
    if (path_ != CommandPath::kHold) {
      tick_missed_ = false;
      if (phase_ == 0) {  // the board's command tick
        u2_ = u1_, u1_ = u0_;
        if (!missing_ || !extrapolate_) {
          u0_ = target, extrapolated_ = false;  // (missing: the target it has, the one before)
        } else if (!extrapolated_) {
          u0_ = 2.0 * u1_ - u2_, extrapolated_ = true;  // the line goes on one period
        } else {
          u0_ = u1_;  // a second missed tick in a row: the line stops where it is
        }
        tick_missed_ = missing_;
        missing_ = false;
      }
      const double tau = phase_ * period_ / steps_;
      if (path_ == CommandPath::kInterpolate) {  // a line from the previous target to the newest
        v_ff = (u0_ - u1_) / period_;
        r = u1_ + v_ff * tau;
      } else {  // kSpline: the quadratic B-spline of the last three targets
        a_ff = (u0_ - 2.0 * u1_ + u2_) / (period_ * period_);
        const double v_knot = (u1_ - u2_) / period_;
        r = 0.5 * (u1_ + u2_) + v_knot * tau + 0.5 * a_ff * tau * tau;
        v_ff = v_knot + a_ff * tau;
      }
      phase_ = (phase_ + 1) % steps_;
    }
    return mass_ * (a_ff + omega_ * omega_ * (r - x) + 2.0 * damping_ * omega_ * (v_ff - v)) + carried_;
  }
  double carried() const { return carried_; }
  // Puts the command tick in phase with a board that has taken `steps` physics steps since its
  // start (its ticks fall on the steps whose count before them is a multiple of the period).
  void set_phase(long long steps) { phase_ = static_cast<int>(steps % steps_); }

 private:
  // The target sent delay_ steps ago (a ring of delay_ + 1 entries).
  double delayed(double sent) {
    if (delay_ == 0) return sent;
    delay_line_[head_] = sent;
    head_ = (head_ + 1) % (delay_ + 1);
    return delay_line_[head_];
  }

  CommandPath path_ = CommandPath::kHold;
  int steps_ = 1;
  double period_ = 0.01, mass_ = 1.0, omega_ = 1.0, damping_ = 1.0, carried_ = 0.0;
  double u0_ = 0.0, u1_ = 0.0, u2_ = 0.0;  // the newest target and the two before it
  int phase_ = 0;                          // physics steps since the last command tick
  int delay_ = 0, head_ = 0;
  // extrapolate_missed_ticks; a missed tick is pending; the last step's tick was one; the last
  // tick extrapolated.
  bool extrapolate_ = false, missing_ = false, tick_missed_ = false, extrapolated_ = false;
  std::array<double, TorsoConfig::kMaxCommandDelaySteps + 1> delay_line_{};
};

}  // namespace robian
