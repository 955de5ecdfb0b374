// The R3P trunk of §4.1 (Fig. 6-7, Table I) as bodies and joints of an ODE world, on a base: the
// world itself (OdeTorso, the trunk bolted down) or the pelvis of a biped (OdeBiped). Both plants
// step it the same way, so that the trunk, its client boards, its sensor and its pushes are one
// piece of code whatever stands under it.
//
// Bodies: C0 (the sensor mount) welded to the base through the 6-axis force sensor at O0; C1
// (the trunk) on C0 through the revolute joint about Y0, locked as in the paper's experiment;
// the X, Y and Z masses (C2, C3, C4) on prismatic joints of C1, each driven by its client
// board's position loop (plant/client_board.h) within its motor's curve. The sensor reading is
// the constraint wrench of C0's mount (ODE joint feedback): the effort the base exerts on C0 at
// O0, F0 and M0 of eq. 18, in the sensor frame (C0's).
//
// Plant-internal: OdeTorso and OdeBiped own one each and expose what their users need.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <random>

#include "plant/client_board.h"
#include "plant/plant.h"
#include "plant/torso_config.h"

struct dxWorld;
struct dxBody;
struct dxJoint;
struct dxThreadingImplementation;

namespace robian {

// ODE's library, initialised once, and its per-thread data allocated in the calling thread: every
// thread that steps a world needs it (the experiment steps several plants on parallel threads).
void init_ode_for_this_thread();

// A world with a threading object of its own: ODE's default one is a single static instance,
// which fails when two worlds step on two threads at once. Destroying it destroys its bodies and
// joints.
class OdeWorld {
 public:
  OdeWorld();
  ~OdeWorld();
  OdeWorld(const OdeWorld&) = delete;
  OdeWorld& operator=(const OdeWorld&) = delete;
  dxWorld* id() const { return world_; }

 private:
  dxWorld* world_ = nullptr;
  dxThreadingImplementation* threading_ = nullptr;
};

class R3pTrunk {
 public:
  static constexpr int kBodies = 5;  // C0, C1, X, Y, Z
  struct BodyState {
    std::array<double, 3> position{}, velocity{};  // centre of mass, world frame
  };

  // Throws std::invalid_argument if the configuration is not physical.
  explicit R3pTrunk(const TorsoConfig& config);
  ~R3pTrunk();
  R3pTrunk(const R3pTrunk&) = delete;
  R3pTrunk& operator=(const R3pTrunk&) = delete;

  // Builds the trunk's bodies and joints in `world` with O0 at `origin` (world frame), C0 welded
  // to `base` (nullptr: to the world), and puts every state back at rest: boards, sensor noise,
  // late commands, counters. The world's gravity, CFM and ERP are the caller's.
  void build(dxWorld* world, dxBody* base, const std::array<double, 3>& origin);
  // Every state but the bodies' back to rest at plant time `time`: the boards, the sensor's
  // noise, late commands, counters (build() ends with it; a biped calls it again once it has
  // settled on its feet).
  void restart(double time);

  // Before the world's step: the command taken (a non-finite one refused whole), the boards'
  // forces on the sliders, the pushes on C1 and C0. Returns the step's status bits so far.
  std::uint32_t before_step(const Command& command);
  // After the world's step: the sensor, encoders and status of this step.
  void after_step(std::uint32_t status);

  const TorsoConfig& config() const { return config_; }
  const Measurement& measurement() const { return measurement_; }
  dxBody* body(int i) const;
  void set_external_force(const ExternalForce& f);
  void clear_external_forces();
  void miss_next_tick() {
    for (ClientBoard& b : boards_) b.miss_next_tick();
  }

  std::uint64_t rejected_commands() const { return rejected_commands_; }
  std::uint64_t late_commands() const { return late_commands_; }
  const BodyState& before(int i) const { return before_[i]; }
  const BodyState& after(int i) const { return after_[i]; }
  double body_mass(int i) const;
  const Wrench& exact_wrench() const { return exact_; }
  const std::array<double, 3>& trunk_force() const { return force_trunk_; }
  const std::array<double, 3>& base_force() const { return force_base_; }
  std::array<double, 3> mass_positions() const;
  // Where the push acts, world frame: TorsoConfig::push_point from O0, in C0's frame.
  std::array<double, 3> push_point_world() const;

 private:
  void read_state(std::array<BodyState, kBodies>& out) const;
  double gaussian();

  TorsoConfig config_;
  struct Ode;  // the bodies, joints and the sensor's joint feedback, in the builder's world
  std::unique_ptr<Ode> ode_;

  Measurement measurement_;
  Wrench exact_;
  std::array<BodyState, kBodies> before_{}, after_{};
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
