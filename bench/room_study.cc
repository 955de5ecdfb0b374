// The room study (issue 10, docs/plant.md "How much room there is"): how much of the RMS force
// the reflex reference and the oracle remove on X and Z, as the hardware and the pushes vary.
// Each run takes an experiment file, changes the values named on the command line, and runs
// the experiment's own references (run_references: the reflex designed on the learning
// stage's pushes, then none, reflex and oracle closed-loop on the ODE torso over the steering
// schedule). Prints one CSV row; bench/room_study.sh runs the grid and draws the figure.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>

#include "runtime/experiment.h"
#include "runtime/references.h"

using namespace robian;

int main(int argc, char** argv) {
  CLI::App app{"The reflex's and the oracle's room on X and Z for one scenario: one CSV row"};
  std::string config, label = "default";
  std::optional<double> speed, stroke, bandwidth, force, memory, learn_s;
  std::optional<std::string> path, profile;
  std::optional<std::vector<double>> amplitude, duration;
  std::optional<std::string> saturations, impulses;
  bool with_admittances = false;
  std::optional<std::uint64_t> seed;
  bool header = false;
  app.add_option("--config", config, "experiment file")->required();
  app.add_option("--label", label, "the row's name");
  app.add_option("--speed", speed, "top speed of the X and Z masses (m/s)");
  app.add_option("--stroke", stroke, "stroke of the X and Z masses (m, each side)");
  app.add_option("--force", force, "motor force limit on X and Z (N)");
  app.add_option("--bandwidth", bandwidth, "position-loop bandwidth of every board (Hz)");
  app.add_option("--path", path, "boards' command path: hold or interpolate");
  app.add_option("--amplitude", amplitude, "X and Z push amplitude range MIN MAX (N)")->expected(2);
  app.add_option("--duration", duration, "X and Z push length range MIN MAX (s)")->expected(2);
  app.add_option("--profile", profile, "push profile: rectangular or smooth");
  app.add_option("--memory", memory, "the reflex filter's memory (s)");
  std::optional<double> fraction;
  app.add_option("--limit-fraction", fraction, "the reflex designed within this fraction of every limit");
  app.add_option("--saturations", saturations,
                 "the reflex's features: saturation levels (N), comma-separated");
  app.add_option("--impulses", impulses,
                 "the reflex's features: impulse clamp levels (N s), comma-separated");
  app.add_flag("--admittances", with_admittances, "the reflex class with an admittance bank");
  std::optional<double> tail;
  app.add_option("--tail", tail, "the reflex class with a FIR tail this long (s), in 0.1 s blocks");
  app.add_option("--learn-seconds", learn_s, "length of the learning stage the reflex is fitted on");
  app.add_option("--seed", seed, "seed of the schedules");
  app.add_flag("--header", header, "print the CSV header first");
  CLI11_PARSE(app, argc, argv);
  try {
    ExperimentConfig c = load_experiment(config);
    if (seed) c.seed = *seed, c.pushes.seed = *seed;
    if (learn_s) c.learn_s = *learn_s;
    for (int a : {0, 2}) {
      ActuatorConfig& act = c.torso.actuator[a];
      if (speed) act.max_speed_mps = *speed;
      if (stroke) act.stroke_m = *stroke;
      if (force) act.max_force_N = *force;
    }
    if (bandwidth)
      for (ActuatorConfig& act : c.torso.actuator) act.bandwidth_hz = *bandwidth;
    if (path) {
      c.torso.command_path = parse_command_path(*path);
      c.torso.command_period_s = c.schedule.propagation_period_s();
    }
    for (PushPhase& phase : c.pushes.phases) {
      if (profile) phase.profile = parse_push_profile(*profile);
      if (phase.axis == Axis::kY) continue;
      if (amplitude) phase.amplitude_N = {(*amplitude)[0], (*amplitude)[1]};
      if (duration) phase.duration_s = {(*duration)[0], (*duration)[1]};
    }
    if (memory) c.reflex.memory_s = *memory;
    if (fraction) c.reflex.limit_fraction = *fraction;
    auto list = [](const std::string& text) {  // "0.25,0.5,1" or "" for none
      std::vector<double> out;
      std::size_t at = 0;
      while (at < text.size()) {
        const std::size_t end = std::min(text.find(',', at), text.size());
        out.push_back(std::stod(text.substr(at, end - at)));
        at = end + 1;
      }
      return out;
    };
    if (saturations) c.reflex.saturations_N = list(*saturations);
    if (impulses) c.reflex.impulse_levels_Ns = list(*impulses);
    if (with_admittances) c.reflex.admittances = ReflexOptions::admittance_bank();
    if (tail) c.reflex.tail_s = *tail;
    c.validate();
    const References r = run_references(c, ReferenceRuns{.onset_oracle = true});
    auto red = [&](const ForceFigures& f, int a) { return reduction_pct(r.none.rms[a], f.rms[a]); };
    if (header)
      std::printf(
          "label,seed,speed_mps,stroke_m,force_N,bandwidth_hz,path,amplitude_N,duration_s,profile,memory_s,"
          "features,"
          "none_x_N,none_z_N,reflex_x_pct,reflex_z_pct,oracle_x_pct,oracle_z_pct,onset_x_pct,onset_z_pct,"
          "reflex_certified,"
          "oracle_certified,design_s\n");
    const ActuatorConfig& x = c.torso.actuator[0];
    const PushPhase& p = c.pushes.phases.front();
    std::printf(
        "%s,%llu,%g,%g,%g,%g,%s,%g-%g,%g-%g,%s,%g,%d,%.4f,%.4f,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f,%d,%d,%.2f\n",
        label.c_str(), static_cast<unsigned long long>(c.seed), x.max_speed_mps, x.stroke_m, x.max_force_N,
        x.bandwidth_hz, std::string(to_string(c.torso.command_path)).c_str(), p.amplitude_N[0],
        p.amplitude_N[1], p.duration_s[0], p.duration_s[1], std::string(to_string(p.profile)).c_str(),
        c.reflex.memory_s, reflex_features(c.reflex), r.none.rms[0], r.none.rms[2], red(r.reflex, 0),
        red(r.reflex, 2), red(r.oracle, 0), red(r.oracle, 2), red(*r.onset_oracle, 0),
        red(*r.onset_oracle, 2), r.reflex_design.certified() ? 1 : 0, r.oracle_certified ? 1 : 0,
        r.design_wall_s);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "room_study: " << e.what() << "\n";
    return 1;
  }
}
