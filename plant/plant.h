// The plant: what the engine controls. The ODE torso (OdeTorso), the biped (OdeBiped), the torso
// on its own clock (ClockedPlant, runtime/) and the Ethernet link to the robot's server board (LinkPlant,
// plant/link/) implement it, so that the engine, the experiment and the tools run unchanged
// against any of them.
//
// Plain data in and out. advance() and measure() are allocation-free and do not throw (ODE
// allocates its per-thread data once, at the first step on each thread); reset() may rebuild
// a simulation; configuration errors are thrown by the constructors.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "plant/balance.h"

namespace robian {

enum class Axis { kX = 0, kY = 1, kZ = 2 };
std::string_view to_string(Axis axis);
// "x", "y", "z" (either case); throws std::invalid_argument otherwise.
Axis parse_axis(std::string_view name);

// The 6-axis wrench measured at O0 in the sensor frame: forces in N, moments in N m.
struct Wrench {
  std::array<double, 3> force{};   // F_X, F_Y, F_Z
  std::array<double, 3> moment{};  // M_X, M_Y, M_Z
};

// Target positions of the X, Y and Z masses along their prismatic joints, in metres from
// their neutral positions (§2: "the outputs of the network are positions (X, Y, Z)").
struct Command {
  std::array<double, 3> target{};
};

enum PlantStatus : std::uint32_t {
  kStatusOk = 0,
  kStatusStrokeLimit = 1u << 0,       // a mass is at a stroke limit
  kStatusForceSaturated = 1u << 1,    // a position loop saturated its motor force
  kStatusCommandRejected = 1u << 2,   // the last command was not finite: positions held
  kStatusRotationUnlocked = 1u << 3,  // the trunk's vertical revolute joint is free
  // The boards' command tick in this step found no new target (a late command); with
  // TorsoConfig::extrapolate_missed_ticks they continued their line. A model of the boards that
  // is told so does the same (ClientBoard::miss_next_tick) and stays with them.
  kStatusTickMissed = 1u << 4,
  // Set by the link plant, never sent by a board:
  kStatusLinkDegraded = 1u << 8,  // measurements late: this one is the newest there is
  kStatusLinkLost = 1u << 9,      // no measurement for too long: do not act on this one
  // The board is not running (HOLD or stopped, its own state): its masses are held where it
  // latched them, not at our targets, so this measurement is no consequence of our commands.
  kStatusBoardHeld = 1u << 10,
};

// How a plant with feet stands at a measurement: a summary of Plant::balance() that travels with
// it (the biped's; unknown for a trunk bolted down and over the link).
struct Stance {
  bool known = false;
  bool fallen = false;                    // since the last stand-up
  std::uint8_t bearing = 0, sliding = 0;  // per foot: bit 0 the right (-Z), bit 1 the left (+Z)
  std::uint32_t falls = 0;                // since the plant's last reset()
  GroundPoint cop{};                      // both feet's centre of pressure (x, z), m
  double margin_m = 0.0;                  // the CoP inside the support polygon's edge (m)
};

struct Measurement {
  double time = 0.0;                // s since reset
  Wrench wrench;                    // 6-axis sensor at O0, sensor frame (N, N m)
  std::array<double, 3> encoder{};  // measured X, Y, Z mass positions (m), quantised
  double trunk_angle = 0.0;         // revolute joint about Y0 (rad)
  std::uint32_t status = kStatusOk;
  // The targets the boards took for the step this measurement ends (m from neutral), where the
  // plant knows them (the simulated torso; not yet the link): an internal model that steps with
  // what was applied rather than what was sent stays with a plant whose board missed a tick.
  std::array<double, 3> applied{};
  bool applied_known = false;
  // The world's vertical (up) in the sensor frame, where the plant measures it: an inclinometer on
  // C0 (the biped, whose sensor turns with the robot; a board sends its own, link protocol 3). A
  // sensor that does not turn (the torso bolted down) and a board without one leave it at Y.
  std::array<double, 3> up{0.0, 1.0, 0.0};
  Stance stance;
};

// What the trunk's weight puts on the sensor's axes beyond F_Y's share, which §6.2 subtracts ("to
// weight the value for the Y-axis"): W (up - Y), exactly 0 for a sensor that does not turn.
inline std::array<double, 3> tilted_weight(const Measurement& m, double weight_N) {
  return {weight_N * m.up[0], weight_N * (m.up[1] - 1.0), weight_N * m.up[2]};
}

// The sensor's force less the trunk's weight however the sensor is turned (gravity compensation):
// what pushes and the masses' motion put on it. For a sensor that does not turn, F_Y - weight_N
// and the other axes as measured, to the bit.
inline std::array<double, 3> force_less_weight(const Measurement& m, double weight_N) {
  const std::array<double, 3> tilted = tilted_weight(m, weight_N);
  return {m.wrench.force[0] - tilted[0], m.wrench.force[1] - weight_N - tilted[1],
          m.wrench.force[2] - tilted[2]};
}

// An external force on one body, constant while it lasts.
struct ExternalForce {
  enum class Body { kTrunk, kBase };  // C1 (F1 of eq. 18) or C0 (F2)
  Body body = Body::kTrunk;
  std::array<double, 3> force{};  // N, world frame
};

// What a plant that is a link to a board says of itself: the link's and the board's state, one
// line for a status bar, the round trip and its counters by name (plant/link/link_plant.h).
struct LinkReport {
  std::string state, board_state, status;
  double rtt_s = 0.0;
  std::vector<std::pair<std::string, std::uint64_t>> counters;
};

// A plant's trunk as something we push (the experiment's pushes, a user's): the simulated torso
// and biped, and a board emulator while it takes its client's pushes.
class Disturbable {
 public:
  virtual void set_external_force(const ExternalForce& f) = 0;
  virtual void clear_external_forces() = 0;

 protected:
  ~Disturbable() = default;
};

class Plant {
 public:
  virtual ~Plant() = default;

  // Back to the initial state: masses at neutral, no external force, time 0.
  virtual void reset() = 0;
  // Hands the plant its commanded positions for the next sensor period (period() seconds): the
  // ODE torso steps at once; a clocked torso or a board takes the command and steps on its own
  // clock. A non-finite target is refused and counted; the plant then holds its positions.
  virtual void advance(const Command& command) = 0;
  // The newest measurement. Not const: a plant on another clock takes it from what that clock
  // published, and a link from what it received.
  virtual Measurement measure() = 0;
  virtual double period() const = 0;

  // The trunk as something to push, or none: a clocked torso takes its pushes on its own clock
  // (ClockedPlant::set_disturbance), a robot's board never (people push it), an emulated board
  // only while it takes its client's (which its hello_ack says: it may change on a reconnect).
  virtual Disturbable* disturbable() { return nullptr; }
  // A run (a stage of the experiment, a Start) begins: a plant that stops on its own (a board's
  // watchdog, when no command came for its stop time) is asked to run again, as an operator's
  // Start would. Nothing to do for a simulated torso.
  virtual void resume() {}
  // Whether the controller's propagation instants should follow the plant's time (the
  // measurements' `time`) rather than the scheduler's own count: a board whose boards' command
  // tick runs on its own clock. P then measures just after a tick, and its command, delayed by
  // the link, is taken at the next tick, a whole period later, every time: the loop model's
  // tick-at-P assumption with a steady delay, instead of a delay that jumps by a period when the
  // link's latency straddles a tick.
  virtual bool propagates_on_plant_time() const { return false; }
  // A link's report, read by anyone that shows it (the experiment's report, the status bar);
  // none for a simulated plant.
  virtual std::optional<LinkReport> link_report() const { return std::nullopt; }
  // A plant with feet (the biped) says how it stands after its last step; none for a trunk
  // bolted down or a board.
  virtual std::optional<Balance> balance() const { return std::nullopt; }
  // After a fall, the robot stood up again at its standing posture, at rest, its clock going on;
  // false for a plant that cannot fall.
  virtual bool stand_up() { return false; }
};

// A plant we simulate (the ODE torso, the biped): its trunk's boards and masses are in reach, as
// a board emulator needs them (plant/link/board_server.h).
class SimulatedPlant : public Plant, public Disturbable {
 public:
  Disturbable* disturbable() override { return this; }
  // The boards' next command tick finds no new target (robian-board's session, when no command
  // came since the last tick).
  virtual void miss_next_tick() = 0;
  // The masses' positions along their joints (m from neutral), unquantised.
  virtual std::array<double, 3> mass_positions() const = 0;
};

}  // namespace robian
