#include "plant/biped_config.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "base/enum_names.h"
#include "base/format.h"
#include "base/json_config.h"
#include "plant/ode_biped.h"
#include "plant/ode_torso.h"

namespace robian {

constexpr EnumNames<LegsConfig::Stepper, 2> kSteppers{
    "solver step",
    {{{LegsConfig::Stepper::kExact, "exact"}, {LegsConfig::Stepper::kIterative, "iterative"}}}};
std::string_view to_string(LegsConfig::Stepper stepper) { return kSteppers.name(stepper); }
LegsConfig::Stepper parse_stepper(std::string_view name) { return kSteppers.parse(name); }

void LegsConfig::validate() const {
  auto positive = [](const char* what, double v) {
    if (!(std::isfinite(v) && v > 0.0)) throw std::invalid_argument(cat(what, " = ", v, ": must be > 0"));
  };
  positive("legs.ankle_height_m", ankle_height_m);
  positive("legs.shank_m", shank_m);
  positive("legs.thigh_m", thigh_m);
  positive("legs.pelvis_height_m", pelvis_height_m);
  positive("legs.hip_width_m", hip_width_m);
  positive("legs.limb_radius_m", limb_radius_m);
  positive("feet.length_m", foot_length_m);
  positive("feet.width_m", foot_width_m);
  positive("feet.height_m", foot_height_m);
  if (!std::isfinite(foot_ahead_m) || std::abs(foot_ahead_m) >= 0.5 * foot_length_m)
    throw std::invalid_argument(cat("feet.ahead_of_ankle_m = ", foot_ahead_m,
                                    ": the ankle must stand over its foot (|x| < ", 0.5 * foot_length_m,
                                    ")"));
  // The ankle inside or above its sole box, never under it.
  if (!(ankle_height_m >= 0.5 * foot_height_m))
    throw std::invalid_argument(
        cat("legs.ankle_height_m = ", ankle_height_m,
            ": below the middle of the sole (feet.height_m / 2 = ", 0.5 * foot_height_m, ")"));
  if (!(foot_width_m < hip_width_m))
    throw std::invalid_argument(cat("feet.width_m = ", foot_width_m,
                                    ": the feet would overlap (legs.hip_width_m = ", hip_width_m, ")"));
  if (!(2.0 * limb_radius_m < std::min(shank_m, thigh_m)))
    throw std::invalid_argument(cat("legs.limb_radius_m = ", limb_radius_m, ": wider than a limb is long"));
  positive("masses_kg.pelvis", pelvis_kg);
  positive("masses_kg.thigh", thigh_kg);
  positive("masses_kg.shank", shank_kg);
  positive("masses_kg.foot", foot_kg);
  positive("joints.servo_time_constant_s", servo_time_constant_s);
  positive("joints.max_speed_rad_s", servo_max_speed_rad_s);
  positive("joints.max_torque_Nm.hip_roll", hip_roll.max_torque_Nm);
  positive("joints.max_torque_Nm.hip_pitch", hip_pitch.max_torque_Nm);
  positive("joints.max_torque_Nm.knee", knee.max_torque_Nm);
  positive("joints.max_torque_Nm.ankle_pitch", ankle_pitch.max_torque_Nm);
  positive("joints.max_torque_Nm.ankle_roll", ankle_roll.max_torque_Nm);
  if (!(friction >= 0.0 && std::isfinite(friction)))
    throw std::invalid_argument(cat("contact.friction = ", friction, ": must be >= 0"));
  positive("contact.stiffness_N_per_m", contact_stiffness_N_per_m);
  if (!(contact_damping_Ns_per_m >= 0.0 && std::isfinite(contact_damping_Ns_per_m)))
    throw std::invalid_argument(
        cat("contact.damping_Ns_per_m = ", contact_damping_Ns_per_m, ": must be >= 0"));
  if (!(fall_tilt_deg > 0.0 && fall_tilt_deg < 90.0))
    throw std::invalid_argument(cat("fall.tilt_deg = ", fall_tilt_deg, ": must lie in ]0, 90["));
  if (!(stand_up_after_s >= 0.0 && std::isfinite(stand_up_after_s)))
    throw std::invalid_argument(cat("fall.stand_up_after_s = ", stand_up_after_s, ": must be >= 0"));
  positive("balance.contact_threshold_N", contact_threshold_N);
  positive("balance.slide_speed_mps", slide_speed_mps);
  if (iterations < 1 || iterations > 1000)
    throw std::invalid_argument(cat("solver.iterations = ", iterations, ": must lie in [1, 1000]"));
}

PlantConfig load_biped_config(const std::filesystem::path& path) {
  using Json = ConfigReader::Json;
  const Json root = ConfigReader::load(path);
  const ConfigReader r(path);
  r.header(root, "robian-biped", 1);
  r.only_keys(root, "",
              {"trunk", "legs", "feet", "masses_kg", "joints", "contact", "fall", "balance", "solver",
               "pelvis_fixed"});
  PlantConfig out;
  // The trunk's own file, relative to this one; its errors name it.
  std::filesystem::path trunk = r.string(root, "", "trunk");
  if (trunk.is_relative()) trunk = path.parent_path() / trunk;
  out.torso = load_torso_config(trunk);

  LegsConfig l;
  const Json& legs = r.object(root, "", "legs");
  r.only_keys(legs, "legs",
              {"ankle_height_m", "shank_m", "thigh_m", "pelvis_height_m", "hip_width_m", "limb_radius_m"});
  l.ankle_height_m = r.number(legs, "legs", "ankle_height_m", 0.0, 1.0, true);
  l.shank_m = r.number(legs, "legs", "shank_m", 0.0, 2.0, true);
  l.thigh_m = r.number(legs, "legs", "thigh_m", 0.0, 2.0, true);
  l.pelvis_height_m = r.number(legs, "legs", "pelvis_height_m", 0.0, 1.0, true);
  l.hip_width_m = r.number(legs, "legs", "hip_width_m", 0.0, 1.0, true);
  l.limb_radius_m = r.number(legs, "legs", "limb_radius_m", 0.0, 0.5, true);

  const Json& feet = r.object(root, "", "feet");
  r.only_keys(feet, "feet", {"length_m", "width_m", "height_m", "ahead_of_ankle_m"});
  l.foot_length_m = r.number(feet, "feet", "length_m", 0.0, 1.0, true);
  l.foot_width_m = r.number(feet, "feet", "width_m", 0.0, 1.0, true);
  l.foot_height_m = r.number(feet, "feet", "height_m", 0.0, 0.5, true);
  l.foot_ahead_m = r.number(feet, "feet", "ahead_of_ankle_m", -0.5, 0.5);

  const Json& masses = r.object(root, "", "masses_kg");
  r.only_keys(masses, "masses_kg", {"pelvis", "thigh", "shank", "foot"});
  l.pelvis_kg = r.number(masses, "masses_kg", "pelvis", 0.0, 1000.0, true);
  l.thigh_kg = r.number(masses, "masses_kg", "thigh", 0.0, 1000.0, true);
  l.shank_kg = r.number(masses, "masses_kg", "shank", 0.0, 1000.0, true);
  l.foot_kg = r.number(masses, "masses_kg", "foot", 0.0, 1000.0, true);

  const Json& joints = r.object(root, "", "joints");
  r.only_keys(joints, "joints", {"servo_time_constant_s", "max_speed_rad_s", "max_torque_Nm", "servos_on"});
  l.servo_time_constant_s = r.number(joints, "joints", "servo_time_constant_s", 0.0, 10.0, true);
  l.servo_max_speed_rad_s = r.number(joints, "joints", "max_speed_rad_s", 0.0, 100.0, true);
  l.servos_on = r.boolean(joints, "joints", "servos_on");
  const Json& torque = r.object(joints, "joints", "max_torque_Nm");
  r.only_keys(torque, "joints.max_torque_Nm", {"hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll"});
  const std::string t = "joints.max_torque_Nm";
  l.hip_roll.max_torque_Nm = r.number(torque, t, "hip_roll", 0.0, 1e4, true);
  l.hip_pitch.max_torque_Nm = r.number(torque, t, "hip_pitch", 0.0, 1e4, true);
  l.knee.max_torque_Nm = r.number(torque, t, "knee", 0.0, 1e4, true);
  l.ankle_pitch.max_torque_Nm = r.number(torque, t, "ankle_pitch", 0.0, 1e4, true);
  l.ankle_roll.max_torque_Nm = r.number(torque, t, "ankle_roll", 0.0, 1e4, true);

  const Json& contact = r.object(root, "", "contact");
  r.only_keys(contact, "contact", {"friction", "stiffness_N_per_m", "damping_Ns_per_m"});
  l.friction = r.number(contact, "contact", "friction", 0.0, 10.0);
  l.contact_stiffness_N_per_m = r.number(contact, "contact", "stiffness_N_per_m", 0.0, 1e9, true);
  l.contact_damping_Ns_per_m = r.number(contact, "contact", "damping_Ns_per_m", 0.0, 1e7);

  const Json& fall = r.object(root, "", "fall");
  r.only_keys(fall, "fall", {"tilt_deg", "stand_up_after_s"});
  l.fall_tilt_deg = r.number(fall, "fall", "tilt_deg", 0.0, 90.0, true);
  l.stand_up_after_s = r.number(fall, "fall", "stand_up_after_s", 0.0, 3600.0);

  const Json& balance = r.object(root, "", "balance");
  r.only_keys(balance, "balance", {"contact_threshold_N", "slide_speed_mps"});
  l.contact_threshold_N = r.number(balance, "balance", "contact_threshold_N", 0.0, 1e4, true);
  l.slide_speed_mps = r.number(balance, "balance", "slide_speed_mps", 0.0, 10.0, true);

  const Json& solver = r.object(root, "", "solver");
  r.only_keys(solver, "solver", {"step", "iterations"});
  const std::string step = r.string(solver, "solver", "step");
  l.stepper = r.checked("solver.step", [&] { return parse_stepper(step); });
  l.iterations = static_cast<int>(r.integer(solver, "solver", "iterations", 1, 1000));

  l.pelvis_fixed = r.boolean(root, "", "pelvis_fixed");
  r.checked("", [&] { l.validate(); });
  out.legs = l;
  return out;
}

PlantConfig load_plant_config(const std::filesystem::path& path) {
  const ConfigReader::Json root = ConfigReader::load(path);
  if (root.is_object() && root.contains("format") && root["format"].is_string()) {
    const std::string format = root["format"];
    if (format == "robian-biped") return load_biped_config(path);
    if (format != "robian-torso")
      ConfigReader(path).fail("format",
                              cat("\"", format, "\": must be \"robian-torso\" or \"robian-biped\""));
  }
  return PlantConfig{load_torso_config(path), std::nullopt};  // its errors name a torso's fields
}

std::unique_ptr<SimulatedPlant> make_plant(const PlantConfig& config) {
  if (config.legs) return std::make_unique<OdeBiped>(config.torso, *config.legs);
  return std::make_unique<OdeTorso>(config.torso);
}

}  // namespace robian
