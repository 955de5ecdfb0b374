// The ROBIAN R3P trunk simulated with ODE (paper §4.1, Fig. 6-7, Table I, eq. 18).
//
// Bodies: C0 (the sensor mount) welded to the lower body through the 6-axis force sensor at
// O0; C1 (the trunk) on C0 through the revolute joint about Y0, locked as in the paper's
// experiment; the X, Y and Z masses (C2, C3, C4) on prismatic joints of C1. Gravity is along
// -Y0. The sensor reading is the constraint wrench of C0's mount (ODE joint feedback): the
// effort the frame exerts on C0 at O0, F0 and M0 of eq. 18, in the sensor (world) frame.
//
// Each prismatic joint is a DC motor under its client board (plant/client_board.h): the
// board's command path makes a reference of the streamed targets, its PD position loop asks
// the motor for a force, and the motor gives what its torque-speed curve allows
// (ActuatorConfig::available_force), within +-stroke.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <random>

#include "plant/client_board.h"
#include "plant/plant.h"
#include "plant/torso_config.h"

namespace robian {

class OdeTorso final : public Plant {
 public:
  // Throws std::invalid_argument if the configuration is not physical.
  explicit OdeTorso(const TorsoConfig& config);
  ~OdeTorso() override;
  OdeTorso(const OdeTorso&) = delete;
  OdeTorso& operator=(const OdeTorso&) = delete;

  void reset() override;
  void advance(const Command& command) override;
  Measurement measure() const override { return measurement_; }
  double period() const override { return config_.step_s; }
  void set_external_force(const ExternalForce& f) override;
  void clear_external_forces() override;

  const TorsoConfig& config() const { return config_; }
  std::uint64_t rejected_commands() const { return rejected_commands_; }
  // New targets that missed the board's tick (TorsoConfig::command_late_probability).
  std::uint64_t late_commands() const { return late_commands_; }
  // The boards' next command tick finds no new target: robian-board's, when its session applied
  // no command since the last tick (TorsoConfig::extrapolate_missed_ticks says what they do).
  void miss_next_tick() {
    for (ClientBoard& b : boards_) b.miss_next_tick();
  }

  // Simulation truth, for validation and reference controllers (no real robot has these).
  // Bodies 0..4 are C0, C1 and the X, Y, Z masses.
  struct BodyState {
    std::array<double, 3> position{}, velocity{};  // centre of mass, world frame
  };
  // State of body i at the start and at the end of the last advance().
  const BodyState& before(int i) const { return before_[i]; }
  const BodyState& after(int i) const { return after_[i]; }
  double body_mass(int i) const;
  // The wrench the last step produced, before sensor bias and noise.
  const Wrench& exact_wrench() const { return exact_; }
  // The external forces applied during the last step: F1 at push_point on C1, F2 at O0 on C0.
  const std::array<double, 3>& trunk_force() const { return force_trunk_; }
  const std::array<double, 3>& base_force() const { return force_base_; }
  // Positions of the masses along their joints (m from neutral), unquantised.
  std::array<double, 3> mass_positions() const;

 private:
  struct Ode;  // the ODE world, bodies and joints
  void build();
  void read_state(std::array<BodyState, 5>& out) const;
  double gaussian();

  TorsoConfig config_;
  std::unique_ptr<Ode> ode_;
  Measurement measurement_;
  Wrench exact_;
  std::array<BodyState, 5> before_{}, after_{};
  std::array<double, 3> force_trunk_{}, force_base_{};
  std::array<double, 3> held_target_{};
  // command_late_probability: the newest target received, and the physics steps the board still
  // goes on with held_target_ before it takes it (0: on time).
  std::array<double, 3> received_{};
  int late_steps_ = 0;
  std::uint64_t late_commands_ = 0;
  std::mt19937_64 late_rng_;
  std::array<ClientBoard, 3> boards_{};
  std::array<double, 3> motor_force_{};  // what each board's loop applied in the last step
  std::array<bool, 3> motor_saturated_{};
  std::uint64_t rejected_commands_ = 0;
  std::mt19937_64 rng_;  // sensor noise; its output sequence is fixed by the standard
  double spare_gaussian_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace robian
