// The whole robot standing: ROBIAN's R3P trunk (plant/r3p_trunk.h) on a pelvis, two legs and two
// box feet on the ground, simulated with ODE (plant/biped_config.h gives the frame and every
// value). Each leg has hip roll and pitch (a universal joint), knee pitch (a hinge) and ankle
// pitch and roll (a universal joint), each held at the standing posture by its servo; the feet
// touch the ground through ODE contacts with Coulomb friction and a soft normal. The 6-axis sensor
// at O0 is the constraint wrench of the trunk's mount on the pelvis (joint feedback), in C0's
// frame: what eq. 18 names, now that the base under the trunk can move.
//
// The robot can fall: balance() reports the centres of pressure (from the contacts' forces), the
// support polygon of the bearing soles, the CoP's margin to its edge, feet lifting and sliding,
// and a fall (a body other than a foot on the ground, or the trunk tilted past fall_tilt_deg),
// which stand_up() undoes. The same Plant interface as the torso's: every controller, reference,
// the experiment and robian-board run on it unchanged.
#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include "plant/biped_config.h"
#include "plant/plant.h"
#include "plant/r3p_trunk.h"

namespace robian {

class OdeBiped final : public SimulatedPlant {
 public:
  // Throws std::invalid_argument if either configuration is not physical.
  OdeBiped(const TorsoConfig& torso, const LegsConfig& legs);
  ~OdeBiped() override;
  OdeBiped(const OdeBiped&) = delete;
  OdeBiped& operator=(const OdeBiped&) = delete;

  void reset() override;  // standing at rest on both feet, time 0, no fall counted
  void advance(const Command& command) override;
  Measurement measure() override;
  double period() const override { return trunk_.config().step_s; }
  void set_external_force(const ExternalForce& f) override { trunk_.set_external_force(f); }
  void clear_external_forces() override { trunk_.clear_external_forces(); }
  std::optional<Balance> balance() const override { return balance_; }
  bool stand_up() override;  // at once (advance() does it stand_up_after_s after a fall)

  const TorsoConfig& torso() const { return trunk_.config(); }
  const LegsConfig& legs() const { return legs_; }
  const R3pTrunk& trunk() const { return trunk_; }
  void miss_next_tick() override { trunk_.miss_next_tick(); }
  std::array<double, 3> mass_positions() const override { return trunk_.mass_positions(); }

  // Simulation truth, for validation (no real robot has these).
  double total_mass() const;
  std::array<double, 3> centre_of_mass() const;  // world frame
  // Kinetic plus potential energy of every body (J), the ground at y = 0.
  double energy() const;
  // The joint angles (rad) of leg `side` (0 right, 1 left): hip roll, hip pitch, knee, ankle
  // pitch, ankle roll.
  std::array<double, 5> joint_angles(int side) const;
  // Every body moved up by `height_m` (> 0: the robot in the air, for a drop), its velocities kept.
  void raise(double height_m);
  // The last step's contacts: how many, and how many of them on bodies other than the feet.
  int contacts() const { return contact_count_; }

 private:
  struct Ode;  // the world's lower body, geoms and contacts
  void build(double time);
  void step(const Command& command);  // one physics step, the trunk's and the legs'
  void servo();
  void collide();
  void measure_balance();
  template <typename F>
  void for_each_body(F&& f) const;  // every body: the lower body's, then the trunk's

  LegsConfig legs_;
  std::unique_ptr<OdeWorld> world_;
  std::unique_ptr<Ode> ode_;
  R3pTrunk trunk_;
  Balance balance_;
  int contact_count_ = 0;
  std::uint64_t falls_ = 0;
  double fallen_s_ = 0.0;  // how long it has lain
};

}  // namespace robian
