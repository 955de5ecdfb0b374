// What stands under the trunk: the legs, feet and ground of the simulated biped (plant/ode_biped.h),
// read with the trunk they carry from a "robian-biped" file (resources/plant/robian-biped.json;
// docs/plant.md, "The biped", gives every value and where it comes from), and the choice between
// the trunk bolted down and the trunk on its legs (PlantConfig, make_plant).
//
// Frame: the torso's. Y0 up (gravity along -Y0), X0 forward (the sagittal plane is (X0, Y0)), Z0 to
// the robot's left (the frontal plane is (Y0, Z0)). The ground is the plane y = 0.
#pragma once

#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string_view>

#include "plant/plant.h"
#include "plant/torso_config.h"

namespace robian {

// One joint's position servo (the leg boards' loops): the joint's motor drives its speed to
// (target - angle) / time_constant_s, at most max_speed_rad_s, with at most max_torque_Nm. ODE
// solves the motor within the step (implicitly), which a PD torque applied before the step could
// not do on bodies as light as a foot at 1 kHz without going unstable.
struct JointServo {
  double max_torque_Nm = 150.0;
};

struct LegsConfig {
  // Geometry (m), standing with straight legs: each leg's ankle, knee and hip on one vertical.
  double ankle_height_m = 0.08;   // ankle joint above the sole
  double shank_m = 0.40;          // ankle to knee
  double thigh_m = 0.40;          // knee to hip
  double pelvis_height_m = 0.07;  // hip joints to O0 (the sensor, the trunk's base)
  double hip_width_m = 0.20;      // between the hip joints, and the feet's centres
  double foot_length_m = 0.22;    // along X
  double foot_width_m = 0.12;     // along Z
  double foot_height_m = 0.05;    // the sole box's thickness
  double foot_ahead_m = 0.0;      // the foot's centre ahead of its ankle
  double limb_radius_m = 0.05;    // thighs and shanks as capsules (contact and inertia)
  // Masses (kg): with the 13 kg trunk, ROBIAN's 30 kg.
  double pelvis_kg = 3.0, thigh_kg = 3.5, shank_kg = 2.5, foot_kg = 1.0;
  // The joints: hip roll and pitch, knee pitch, ankle pitch and roll, per leg.
  double servo_time_constant_s = 0.02;
  double servo_max_speed_rad_s = 6.0;
  JointServo hip_roll{120.0}, hip_pitch{150.0}, knee{150.0}, ankle_pitch{100.0}, ankle_roll{80.0};
  bool servos_on = true;  // false: the joints free (a test of the mechanics alone)
  // Ground contact, per contact point: Coulomb friction (ODE's pyramid, scaled by the normal force)
  // and a spring-damper normal (ODE's soft ERP and CFM from these).
  double friction = 0.8;
  double contact_stiffness_N_per_m = 4.0e4;
  double contact_damping_Ns_per_m = 800.0;
  // A fall: a body other than a foot touches the ground, or the trunk tilts past this angle.
  double fall_tilt_deg = 30.0;
  // After a fall the robot lies this long, then stands again at its posture, at rest, its clock
  // going on (an operator lifting it): the experiment counts the fall and carries on.
  double stand_up_after_s = 1.0;
  // A foot bears weight above this normal force (N) and slides above this sole speed (m/s).
  double contact_threshold_N = 1.0;
  double slide_speed_mps = 0.01;
  // ODE's step: "exact" (dWorldStep, a direct solve) or "iterative" (dWorldQuickStep, with
  // `iterations` sweeps): plant_bench measures both.
  enum class Stepper { kExact, kIterative };
  Stepper stepper = Stepper::kExact;
  int iterations = 30;
  // A test rig: the pelvis welded to the world, the legs hanging.
  bool pelvis_fixed = false;

  double lower_mass() const { return pelvis_kg + 2.0 * (thigh_kg + shank_kg + foot_kg); }
  double hip_height() const { return ankle_height_m + shank_m + thigh_m; }
  double sensor_height() const { return hip_height() + pelvis_height_m; }  // O0 above the ground
  // Throws std::invalid_argument naming the field and value.
  void validate() const;
};

std::string_view to_string(LegsConfig::Stepper stepper);
LegsConfig::Stepper parse_stepper(std::string_view name);  // throws std::invalid_argument

// A plant file's content: the trunk, and the legs it stands on if it is a biped.
struct PlantConfig {
  TorsoConfig torso;
  std::optional<LegsConfig> legs;
  std::string_view kind() const { return legs ? "biped" : "torso"; }
};

// Reads a "robian-biped" file: its trunk (a "robian-torso" file it names, relative to it) and its
// legs. Throws FileError naming the file, the field and the value.
PlantConfig load_biped_config(const std::filesystem::path& path);
// Reads a plant file of either format ("robian-torso": the trunk bolted down).
PlantConfig load_plant_config(const std::filesystem::path& path);

// The simulated plant of a configuration: an OdeTorso, or an OdeBiped.
std::unique_ptr<SimulatedPlant> make_plant(const PlantConfig& config);

}  // namespace robian
