#include "plant/torso_config.h"

#include <algorithm>

#include <cmath>
#include <stdexcept>

#include "base/enum_names.h"
#include "base/format.h"
#include "base/json_config.h"

namespace robian {

constexpr EnumNames<CommandPath, 3> kCommandPaths{"command path",
                                                  {{{CommandPath::kHold, "hold"},
                                                    {CommandPath::kInterpolate, "interpolate"},
                                                    {CommandPath::kSpline, "spline"}}}};
std::string_view to_string(CommandPath path) { return kCommandPaths.name(path); }
CommandPath parse_command_path(std::string_view name) { return kCommandPaths.parse(name); }

int TorsoConfig::steps_per_command() const {
  return std::max(1, static_cast<int>(std::lround(command_period_s / step_s)));
}

int TorsoConfig::command_delay_steps() const {
  return static_cast<int>(std::lround(command_delay_s / step_s));
}

void TorsoConfig::validate() const {
  auto positive = [](const char* what, double v) {
    if (!(std::isfinite(v) && v > 0.0)) throw std::invalid_argument(cat(what, " = ", v, ": must be > 0"));
  };
  positive("gravity", gravity);
  // The board announces its step as the measurement period, which the link protocol bounds.
  if (!(step_s >= 1e-4 && step_s <= 0.01))
    throw std::invalid_argument(cat("step_s = ", step_s, ": must lie in [1e-4, 0.01] s"));
  positive("l1", l1);
  positive("l2", l2);
  positive("masses.c0", m0);
  positive("masses.c1", m1);
  for (int a = 0; a < 3; ++a) {
    positive(a == 0 ? "masses.x" : a == 1 ? "masses.y" : "masses.z", mass[a]);
    const ActuatorConfig& c = actuator[a];
    positive("actuator stroke_m", c.stroke_m);
    positive("actuator max_force_N", c.max_force_N);
    positive("actuator max_speed_mps", c.max_speed_mps);
    positive("actuator bandwidth_hz", c.bandwidth_hz);
    positive("actuator damping", c.damping);
  }
  positive("inertia_y", inertia_y);
  positive("command_path.period_s", command_period_s);
  if (std::abs(command_period_s / step_s - std::round(command_period_s / step_s)) >
          1e-9 * (command_period_s / step_s) ||
      command_period_s < step_s * (1 - 1e-9))
    throw std::invalid_argument(cat("command_path.period_s = ", command_period_s,
                                    ": must be a whole number of physics steps (step_s = ", step_s, ")"));
  if (!(command_delay_s >= 0.0) || !(command_delay_s <= (kMaxCommandDelaySteps + 0.5) * step_s) ||
      std::abs(command_delay_s / step_s - std::round(command_delay_s / step_s)) > 1e-6 ||
      command_delay_steps() > kMaxCommandDelaySteps)
    throw std::invalid_argument(cat("command_path.delay_s = ", command_delay_s,
                                    ": must be a whole number of physics steps (step_s = ", step_s,
                                    "), from 0 to ", kMaxCommandDelaySteps, " of them"));
  if (!(command_late_probability >= 0.0 && command_late_probability <= kMaxLateProbability))
    throw std::invalid_argument(cat("command_path.late_probability = ", command_late_probability,
                                    ": must lie in [0, ", kMaxLateProbability, "]"));
  if (!(sensor.force_noise_N >= 0.0 && sensor.moment_noise_Nm >= 0.0))
    throw std::invalid_argument("sensor noise must be >= 0");
  positive("sensor.encoder_resolution_m", sensor.encoder_resolution_m);
  for (const BaseMode& b : base_mode)
    if (b.gain != 0.0 && !(std::abs(b.gain) <= 10.0 && b.frequency_hz > 0.0 && b.frequency_hz <= 100.0 &&
                           b.damping >= 0.0 && b.damping <= 10.0))
      throw std::invalid_argument(
          cat("base mode: gain ", b.gain, ", ", b.frequency_hz, " Hz, damping ", b.damping,
              ": expected a gain in [-10, 10], a frequency in ]0, 100] Hz and a damping in [0, 10]"));
}

double ActuatorConfig::available_force(double command, double velocity) const {
  const double f = std::clamp(command, -max_force_N, max_force_N);
  if (f * velocity <= 0.0) return f;  // braking (or at rest): the full force
  const double limit = max_force_N * std::max(0.0, 1.0 - std::abs(velocity) / max_speed_mps);
  return std::clamp(f, -limit, limit);
}

TorsoConfig load_torso_config(const std::filesystem::path& path) {
  using Json = ConfigReader::Json;
  const Json root = ConfigReader::load(path);
  const ConfigReader r(path);
  r.header(root, "robian-torso", 1);
  r.only_keys(root, "",
              {"gravity", "step_s", "geometry", "masses_kg", "inertia_y_kgm2", "rotation_locked",
               "push_point_m", "actuators", "sensor", "command_path"});
  TorsoConfig c;
  c.gravity = r.number(root, "", "gravity", 0.0, 100.0, true);
  c.step_s = r.number(root, "", "step_s", 1e-4, 0.01);

  const Json& geometry = r.object(root, "", "geometry");
  r.only_keys(geometry, "geometry", {"l1", "l2"});
  c.l1 = r.number(geometry, "geometry", "l1", 0.0, 2.0, true);
  c.l2 = r.number(geometry, "geometry", "l2", 0.0, 2.0, true);
  c.place_masses();

  const Json& masses = r.object(root, "", "masses_kg");
  r.only_keys(masses, "masses_kg", {"c0", "c1", "x", "y", "z"});
  c.m0 = r.number(masses, "masses_kg", "c0", 0.0, 1000.0, true);
  c.m1 = r.number(masses, "masses_kg", "c1", 0.0, 1000.0, true);
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) c.mass[a] = r.number(masses, "masses_kg", axes[a], 0.0, 1000.0, true);

  c.inertia_y = r.number(root, "", "inertia_y_kgm2", 0.0, 1000.0, true);
  c.rotation_locked = r.boolean(root, "", "rotation_locked");
  c.push_point = r.vector3(root, "", "push_point_m", -2.0, 2.0);

  const Json& actuators = r.object(root, "", "actuators");
  r.only_keys(actuators, "actuators", {"x", "y", "z"});
  for (int a = 0; a < 3; ++a) {
    const std::string where = std::string("actuators.") + axes[a];
    const Json& j = r.object(actuators, "actuators", axes[a]);
    r.only_keys(j, where, {"stroke_m", "max_force_N", "max_speed_mps", "bandwidth_hz", "damping"});
    ActuatorConfig& act = c.actuator[a];
    act.stroke_m = r.number(j, where, "stroke_m", 0.0, 1.0, true);
    act.max_force_N = r.number(j, where, "max_force_N", 0.0, 1e4, true);
    act.max_speed_mps = r.number(j, where, "max_speed_mps", 0.0, 10.0, true);
    act.bandwidth_hz = r.number(j, where, "bandwidth_hz", 0.0, 200.0, true);
    act.damping = r.number(j, where, "damping", 0.0, 10.0, true);
  }

  // Optional: files written before the command path existed hold each target (kHold).
  if (root.contains("command_path")) {
    const Json& command = r.object(root, "", "command_path");
    r.only_keys(command, "command_path", {"mode", "period_s", "delay_s", "late_probability", "missed_tick"});
    const std::string mode = r.string(command, "command_path", "mode");
    c.command_path = r.checked("command_path.mode", [&] { return parse_command_path(mode); });
    c.command_period_s = r.number(command, "command_path", "period_s", 0.0, 1.0, true);
    if (command.contains("delay_s"))
      c.command_delay_s = r.number(command, "command_path", "delay_s", 0.0, 1.0);
    if (command.contains("late_probability"))
      c.command_late_probability =
          r.number(command, "command_path", "late_probability", 0.0, TorsoConfig::kMaxLateProbability);
    if (command.contains("missed_tick")) {
      const std::string policy = r.string(command, "command_path", "missed_tick");
      if (policy != "hold" && policy != "extrapolate")
        r.fail("command_path.missed_tick", cat("\"", policy, "\": must be \"hold\" or \"extrapolate\""));
      c.extrapolate_missed_ticks = policy == "extrapolate";
    }
  }

  const Json& sensor = r.object(root, "", "sensor");
  r.only_keys(
      sensor, "sensor",
      {"force_noise_N", "moment_noise_Nm", "force_bias_N", "moment_bias_Nm", "encoder_resolution_m", "seed"});
  c.sensor.force_noise_N = r.number(sensor, "sensor", "force_noise_N", 0.0, 1e3);
  c.sensor.moment_noise_Nm = r.number(sensor, "sensor", "moment_noise_Nm", 0.0, 1e3);
  c.sensor.force_bias_N = r.vector3(sensor, "sensor", "force_bias_N", -1e3, 1e3);
  c.sensor.moment_bias_Nm = r.vector3(sensor, "sensor", "moment_bias_Nm", -1e3, 1e3);
  c.sensor.encoder_resolution_m = r.number(sensor, "sensor", "encoder_resolution_m", 0.0, 0.01, true);
  c.sensor.seed = static_cast<std::uint64_t>(r.integer(sensor, "sensor", "seed", 0, INT64_MAX));
  r.checked("", [&] { c.validate(); });
  return c;
}

}  // namespace robian
