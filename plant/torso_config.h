// Physical parameters of the simulated ROBIAN torso (paper §4.1, Table I, Fig. 6-7), read from
// a "robian-torso" JSON file (resources/plant/robian-torso.json documents every value and where
// it comes from).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string_view>

namespace robian {

struct ActuatorConfig {
  double stroke_m = 0.08;      // travel each side of neutral
  double max_force_N = 80.0;   // motor force limit
  double max_speed_mps = 0.8;  // velocity limit
  // The client board's local position loop, a PD on the motor force with the command path's
  // reference r, velocity v_ff and acceleration a_ff fed forward (plant/client_board.h):
  //   F = m (a_ff + w^2 (r - x) + 2 zeta w (v_ff - v))  (+ m g on Y, the board holds the weight),
  // w = 2 pi bandwidth_hz; then the DC motor's limits (ActuatorConfig::available_force).
  double bandwidth_hz = 5.0;
  double damping = 1.0;
  double omega() const { return 2.0 * 3.141592653589793 * bandwidth_hz; }
  // A DC motor's linear torque-speed curve: full force when braking or at rest, none at the
  // no-load speed max_speed_mps. Returns the command clamped to what the motor can give.
  double available_force(double command_N, double velocity) const;
};

// How a client board turns the targets it is sent (one per propagation period) into the
// reference its position loop tracks (§2: the targets "modify the actuator speed").
//   kHold:        the newest target is the reference at once, until the next one: a step
//                 into the PD loop every period;
//   kInterpolate: at each tick of its command period the board takes the newest target and
//                 moves the reference from the previous one to it in a straight line over
//                 the period, with that line's velocity fed forward to the loop (position
//                 streaming as industrial arms do it): a period of delay, no step, but a
//                 velocity step at every tick;
//   kSpline:      the reference is the quadratic B-spline of the targets (through the
//                 midpoints of successive targets), its velocity and acceleration fed
//                 forward: continuous velocity, one constant acceleration per period, the
//                 targets' second difference; 1.5 periods of delay.
enum class CommandPath { kHold, kInterpolate, kSpline };

std::string_view to_string(CommandPath path);
CommandPath parse_command_path(std::string_view name);  // throws std::invalid_argument

struct SensorConfig {
  double force_noise_N = 0.0;    // standard deviation of white noise on each force
  double moment_noise_Nm = 0.0;  // ... on each moment
  std::array<double, 3> force_bias_N{};
  std::array<double, 3> moment_bias_Nm{};
  double encoder_resolution_m = 1e-5;  // incremental encoders: one count
  std::uint64_t seed = 1;
};

// What a base that moves under the trunk does to the sensor, along one axis, as a loop model sees
// it (plant/linear_loop.h): a robot rocking on its soles carries the trunk with it, and the sensor
// feels the trunk's inertia, gain * q'' with  q'' + 2 zeta w q' + w^2 q = m a  (the moving mass's
// force; w = 2 pi frequency_hz). Identified from a standing robot's response
// (runtime/identification.h, identify_loop); none (gain 0) for the trunk bolted down. Only the
// models have it: the ODE plants are their own physics.
struct BaseMode {
  double gain = 0.0;  // dimensionless; negative where the base moves against the mass
  double frequency_hz = 0.0;
  double damping = 0.0;  // zeta
};

struct TorsoConfig {
  double gravity = 9.81;      // m/s^2, along -Y0
  double step_s = 0.001;      // physics step = sensor period (§5.2: measurement every 1 ms)
  double l1 = 0.1, l2 = 0.2;  // Table I
  // Table I masses: C0 (sensor mount), C1 (trunk), C2, C3, C4 (the X, Y and Z masses).
  double m0 = 0.5, m1 = 5.0;
  std::array<double, 3> mass{2.0, 3.0, 2.5};
  double inertia_y = 0.28;      // whole trunk about Y0 (Table I)
  bool rotation_locked = true;  // as in the paper's experiment (§6.2)
  // Where F1 acts on C1, and where each mass sits at neutral, from O0 (m).
  std::array<double, 3> push_point{0.0, 0.3, 0.0};
  std::array<std::array<double, 3>, 3> mass_neutral{};  // set from l1, l2 by default
  std::array<ActuatorConfig, 3> actuator{};
  CommandPath command_path = CommandPath::kHold;
  double command_period_s =
      0.01;  // the board's command tick (the interpolating and spline paths), whole steps
  // How long a target takes from the controller to the board's loop, whole physics steps, at
  // most kMaxCommandDelaySteps: 0 in the simulation, the link's delivery and the board's step
  // over a link. A model with the delay of its plant predicts the loop that plant closes.
  static constexpr int kMaxCommandDelaySteps = 64;
  double command_delay_s = 0.0;
  int command_delay_steps() const;
  // A link's glitch, for studying it in lockstep: each new target misses the board's next tick
  // with this probability (a datagram late by a period), and the board goes on with the target
  // before it for one more command period, then takes the newest (OdeTorso::late_commands counts
  // them). The draws have a generator of their own, so a torso without them is unchanged.
  static constexpr double kMaxLateProbability = 0.5;
  double command_late_probability = 0.0;
  // What an interpolating or spline board does at a tick that found no new target (a late
  // command: OdeTorso's late_probability, or robian-board's session): false holds the last
  // target, so the masses' line stops for a period and the next tick's is twice as steep, which
  // the sensor feels as m 2 zeta w v; true continues the line one period (the last step again),
  // and the next target's line starts from there (command_path.missed_tick: "hold", "extrapolate").
  bool extrapolate_missed_ticks = false;
  SensorConfig sensor;
  std::array<BaseMode, 3> base_mode{};  // a loop model's (above); the plants ignore it

  TorsoConfig() { place_masses(); }
  // Fig. 7 geometry (our reading; the figure gives L1 and L2 only): C1's centre at height L1
  // above O0, the Y mass on the vertical axis there, the X and Z masses at the top of the
  // trunk, L1 + L2 above O0.
  void place_masses() { mass_neutral = {{{0.0, l1 + l2, 0.0}, {0.0, l1, 0.0}, {0.0, l1 + l2, 0.0}}}; }
  double total_mass() const { return m0 + m1 + mass[0] + mass[1] + mass[2]; }
  int steps_per_command() const;  // command_period_s in physics steps
  // Throws std::invalid_argument naming the field and value.
  void validate() const;
};

// Reads a robian-torso file; throws FileError naming the file, field and value.
TorsoConfig load_torso_config(const std::filesystem::path& path);

}  // namespace robian
