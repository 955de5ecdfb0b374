// The ROBIAN R3P trunk simulated with ODE (paper §4.1, Fig. 6-7, Table I, eq. 18), bolted to the
// world as on the test bench: the trunk of plant/r3p_trunk.h (C0 welded to the lower body
// through the 6-axis sensor at O0, C1 on C0 about Y0, the X, Y and Z masses on their prismatic
// joints under their client boards) with nothing under it that can move. Gravity is along -Y0;
// the sensor frame is the world's.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <random>

#include "plant/plant.h"
#include "plant/r3p_trunk.h"
#include "plant/torso_config.h"

namespace robian {

class OdeTorso final : public SimulatedPlant {
 public:
  // Throws std::invalid_argument if the configuration is not physical.
  explicit OdeTorso(const TorsoConfig& config);
  ~OdeTorso() override;
  OdeTorso(const OdeTorso&) = delete;
  OdeTorso& operator=(const OdeTorso&) = delete;

  void reset() override;
  void advance(const Command& command) override;
  Measurement measure() override { return trunk_.measurement(); }
  double period() const override { return trunk_.config().step_s; }
  void set_external_force(const ExternalForce& f) override;
  void clear_external_forces() override;

  const TorsoConfig& config() const { return trunk_.config(); }
  std::uint64_t rejected_commands() const { return trunk_.rejected_commands(); }
  // New targets that missed the board's tick (TorsoConfig::command_late_probability).
  std::uint64_t late_commands() const { return trunk_.late_commands(); }
  // The boards' next command tick finds no new target: robian-board's, when its session applied
  // no command since the last tick (TorsoConfig::extrapolate_missed_ticks says what they do).
  void miss_next_tick() override { trunk_.miss_next_tick(); }

  // Simulation truth, for validation and reference controllers (no real robot has these).
  // Bodies 0..4 are C0, C1 and the X, Y, Z masses.
  using BodyState = R3pTrunk::BodyState;
  // State of body i at the start and at the end of the last advance().
  const BodyState& before(int i) const { return trunk_.before(i); }
  const BodyState& after(int i) const { return trunk_.after(i); }
  double body_mass(int i) const { return trunk_.body_mass(i); }
  // The wrench the last step produced, before sensor bias and noise.
  const Wrench& exact_wrench() const { return trunk_.exact_wrench(); }
  // The external forces applied during the last step: F1 at push_point on C1, F2 at O0 on C0.
  const std::array<double, 3>& trunk_force() const { return trunk_.trunk_force(); }
  const std::array<double, 3>& base_force() const { return trunk_.base_force(); }
  // Positions of the masses along their joints (m from neutral), unquantised.
  std::array<double, 3> mass_positions() const override { return trunk_.mass_positions(); }

 private:
  std::unique_ptr<OdeWorld> world_;
  R3pTrunk trunk_;
};

}  // namespace robian
