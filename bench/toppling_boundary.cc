// The biped's toppling boundary (issue 29, item 4): one smooth push (F sin^2) on the trunk, of
// amplitude x duration on a grid, along X or Z, on a fresh biped standing at rest; whether it
// falls within 3 s of the push's start. For none (the masses held at neutral) and, with
// --network, for a learned network steering frozen (its experiment's controller, in lockstep).
// Writes a CSV (axis, controller, amplitude_N, duration_s, fell) and an SVG of the two
// boundaries per axis.
//   build/bench/toppling_boundary [--config resources/experiments/biped.json] [--network N.json]
//                                 [--seed S] [--out runs/toppling]
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <vector>

#include "engine/network_file.h"
#include "runtime/experiment.h"
#include "runtime/references.h"

using namespace robian;

namespace {

constexpr double kAmplitudes_N[] = {10, 15, 20, 25, 30, 35, 40, 50, 60, 80};
constexpr double kDurations_s[] = {0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0};
constexpr double kPushAt_s = 0.5, kWatch_s = 3.0;

// One push on a fresh biped: did it fall? `network` null: none.
// `k`: the settings it steers with (steering_settings: the loop model its push estimate needs).
bool falls(const ExperimentConfig& c, const ControllerConfig& k, const Parameters* network, Axis axis,
           double force, double duration) {
  const std::unique_ptr<Plant> plant = make_plant(experiment_plant(c));
  BalanceController controller(k, network ? *network : initial_parameters(k.spec, c.init, c.seed));
  controller.set_learning(false);
  if (!network) controller.hold_at_neutral();
  const Push push{kPushAt_s, duration, axis, force, PushProfile::kSmooth};
  bool fell = false;
  RunPlan plan;
  plan.seconds = kPushAt_s + duration + kWatch_s;
  plan.learn = false;
  plan.disturbance = [&push, axis](double t) {
    std::array<double, 3> f{};
    f[static_cast<int>(axis)] = push.force_at(t);
    return f;
  };
  plan.on_measurement = [&fell](const Measurement& m, const std::array<double, 3>&) {
    fell = fell || m.stance.fallen;
  };
  run_lockstep(*plant, controller, c.schedule, plan);
  return fell;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "The biped's toppling boundary: amplitude x duration of one push, none against a learned network"};
  std::string config = "resources/experiments/biped.json", network_file, out = "runs/toppling";
  app.add_option("--config", config, "a biped's experiment file");
  app.add_option("--network", network_file, "a learned network (robian run's network.json) to steer with");
  app.add_option("--out", out, "directory for toppling.csv and toppling.svg");
  std::optional<std::uint64_t> seed;
  app.add_option("--seed", seed,
                 "the seed the network learnt with: its stand's identification is redone with it");
  CLI11_PARSE(app, argc, argv);
  try {
    ExperimentConfig c = load_experiment(config);
    if (seed) c.reseed(*seed);
    if (!c.legs) throw std::invalid_argument(config + ": its plant is not a biped's");
    std::optional<Parameters> network;
    if (!network_file.empty()) network = load_network(network_file).parameters;
    const ControllerConfig settings = steering_settings(c);
    std::filesystem::create_directories(out);
    std::ofstream csv(std::filesystem::path(out) / "toppling.csv");
    csv << "axis,controller,amplitude_N,duration_s,fell\n";
    // fell[axis][controller][amplitude][duration]
    std::vector<std::vector<std::vector<std::vector<bool>>>> grid(2);
    const int controllers = network ? 2 : 1;
    for (int ax = 0; ax < 2; ++ax) {
      const Axis axis = ax == 0 ? Axis::kX : Axis::kZ;
      grid[ax].resize(controllers);
      for (int who = 0; who < controllers; ++who) {
        auto& g = grid[ax][who];
        for (double a : kAmplitudes_N) {
          g.emplace_back();
          for (double d : kDurations_s) {
            const bool f = falls(c, settings, who == 0 ? nullptr : &*network, axis, a, d);
            g.back().push_back(f);
            csv << to_string(axis) << "," << (who == 0 ? "none" : "learned") << "," << a << "," << d << ","
                << (f ? 1 : 0) << "\n";
          }
        }
        int fell = 0;
        for (const auto& row : g)
          for (bool f : row) fell += f;
        std::printf("%s, %s: %d of %zu pushes topple it\n", to_string(axis).data(),
                    who == 0 ? "none" : "learned", fell, std::size(kAmplitudes_N) * std::size(kDurations_s));
      }
    }
    // The figure: per axis a grid (durations across, amplitudes up), a cell red where none falls,
    // its inner square blue where the learned network falls.
    std::ofstream svg(std::filesystem::path(out) / "toppling.svg");
    const int cell = 28, left = 60, top = 40, gap = 80;
    const int w = static_cast<int>(std::size(kDurations_s)) * cell,
              h = static_cast<int>(std::size(kAmplitudes_N)) * cell;
    svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << 2 * (left + w) + gap << "' height='"
        << top + h + 70
        << "' font-family='sans-serif' font-size='11'>\n<rect width='100%' height='100%' fill='white'/>\n";
    for (int ax = 0; ax < 2; ++ax) {
      const int x0 = left + ax * (left + w + gap);
      svg << "<text x='" << x0 << "' y='20' font-size='13'>push along "
          << (ax == 0 ? "X (sagittal)" : "Z (lateral)") << "</text>\n";
      for (std::size_t i = 0; i < std::size(kAmplitudes_N); ++i) {
        const int y = top + h - static_cast<int>(i + 1) * cell;
        svg << "<text x='" << x0 - 6 << "' y='" << y + cell / 2 + 4 << "' text-anchor='end'>"
            << kAmplitudes_N[i] << " N</text>\n";
        for (std::size_t j = 0; j < std::size(kDurations_s); ++j) {
          const int x = x0 + static_cast<int>(j) * cell;
          svg << "<rect x='" << x << "' y='" << y << "' width='" << cell - 2 << "' height='" << cell - 2
              << "' fill='" << (grid[ax][0][i][j] ? "#e06666" : "#d9ead3") << "'/>\n";
          if (controllers > 1 && grid[ax][1][i][j])
            svg << "<rect x='" << x + 7 << "' y='" << y + 7 << "' width='" << cell - 16 << "' height='"
                << cell - 16 << "' fill='#3d85c6'/>\n";
        }
      }
      for (std::size_t j = 0; j < std::size(kDurations_s); ++j)
        svg << "<text x='" << x0 + static_cast<int>(j) * cell + cell / 2 - 1 << "' y='" << top + h + 14
            << "' text-anchor='middle'>" << kDurations_s[j] << "</text>\n";
      svg << "<text x='" << x0 + w / 2 << "' y='" << top + h + 30
          << "' text-anchor='middle'>duration (s)</text>\n";
    }
    svg << "<text x='" << left << "' y='" << top + h + 55 << "'>red: none falls; green: none stands"
        << (controllers > 1 ? "; blue square: the learned network falls" : "")
        << " (one smooth push, 3 s watched)</text>\n</svg>\n";
    std::printf("wrote %s/toppling.csv and toppling.svg\n", out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "toppling_boundary: %s\n", e.what());
    return 1;
  }
  return 0;
}
