// What causal feedback through the masses does to the biped's falls (issue 29; docs/plant.md,
// "Pushes calibrated to the toppling limit"): hand-written laws, each steering the biped alone on
// an experiment's steering schedule (biped.json with resources/pushes/biped-toppling.json by
// default), beside none, and the falls each meets, told by their pushes. The laws:
//   tilt KP:KD     the inclinometer's lean (rad) and its rate (rad/s) to the X and Z targets (m per
//                  rad, m per rad/s): the mass sent towards the lean (KP > 0), or against it;
//   admittance M:F a virtual mass M (kg) on a spring of F Hz, damped critically, driven by the
//                  sensor's force less the trunk's weight: the mass yields to a push as a softer
//                  trunk would (M > 0), or the other way;
//   reflex         the reflex's class (reference/reflex.h) designed for the least RMS force on
//                  design_s of the steering schedule's own kind of pushes (another seed): the best
//                  causal force feedback of its class on these pushes, not on the paper's;
//   onset oracle   the oracle planning each push from its first instant (reference_controllers.h),
//                  through the boards' command path and streamed past it: what knowing a push's
//                  course, and not feedback, does.
// Every law keeps its targets within 0.85 of the strokes. The table: per law, the falls per seed,
// their sum, and the falls of pushes none stood.
//   build/bench/causal_balance [--config F] [--steer-pushes F] [--seeds S...] [--tilt KP:KD ...]
//                              [--admittance M:F ...] [--design-s S]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "reference/reference_controllers.h"
#include "reference/reflex.h"
#include "runtime/experiment_config.h"
#include "runtime/references.h"

using namespace robian;

namespace {

using Law = std::function<Command(const Measurement&)>;

std::pair<double, double> pair_of(const std::string& text) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) throw std::invalid_argument(text + ": expected A:B");
  auto number = [&text](const std::string& part) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (part.empty() || used != part.size() || !std::isfinite(v))
      throw std::invalid_argument(text + ": expected two finite numbers A:B");
    return v;
  };
  return {number(text.substr(0, colon)), number(text.substr(colon + 1))};
}

constexpr int kLateral[2] = {0, 2};  // the X and Z masses

// The lean from the inclinometer: a robot leaning towards +X (+Z) has the world's up towards -X
// (-Z) in the sensor frame. Its rate is filtered over 20 ms.
Law tilt_law(double kp, double kd, double h, std::array<double, 3> limit) {
  struct State {
    std::array<double, 2> last{}, rate{};
    bool started = false;
  };
  return [kp, kd, h, limit, s = State{}](const Measurement& m) mutable {
    Command command;
    const double smooth = h / (0.02 + h);
    for (int i = 0; i < 2; ++i) {
      const double lean = -m.up[kLateral[i]];
      if (s.started) s.rate[i] += smooth * ((lean - s.last[i]) / h - s.rate[i]);
      s.last[i] = lean;
      command.target[kLateral[i]] = std::clamp(kp * lean + kd * s.rate[i], -limit[i], limit[i]);
    }
    s.started = true;
    return command;
  };
}

Law admittance_law(double mass, double hz, double h, double weight_N, std::array<double, 3> limit) {
  struct State {
    std::array<double, 2> x{}, v{};
  };
  return [mass, hz, h, weight_N, limit, s = State{}](const Measurement& m) mutable {
    Command command;
    const double w = 2.0 * M_PI * hz;
    const std::array<double, 3> f = force_less_weight(m, weight_N);
    for (int i = 0; i < 2; ++i) {
      const double a = -f[kLateral[i]] / mass - 2.0 * w * s.v[i] - w * w * s.x[i];
      s.v[i] += a * h;
      s.x[i] = std::clamp(s.x[i] + s.v[i] * h, -limit[i], limit[i]);
      command.target[kLateral[i]] = s.x[i];
    }
    return command;
  };
}

struct Row {
  std::string name;
  std::vector<std::set<int>> falls;  // per seed, the pushes it fell at
};

std::set<int> fall_pushes(const ForceFigures& f) {
  return f.balance ? std::set<int>(f.balance->fall_pushes.begin(), f.balance->fall_pushes.end())
                   : std::set<int>{};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Falls of the biped under causal feedback laws on calibrated pushes, against none"};
  std::string config = "resources/experiments/biped.json",
              steer_pushes = "resources/pushes/biped-toppling.json";
  std::vector<std::uint64_t> seeds{21, 22, 23, 24, 25, 26};
  std::vector<std::string> tilts{"2:-0.2", "5:0", "-2:-0.2", "0:0.2"}, admittances{"16:1", "8:2"};
  double design_s = 300.0;
  app.add_option("--config", config, "a biped's experiment file");
  app.add_option("--steer-pushes", steer_pushes, "the steering schedule's kind of pushes");
  app.add_option("--seeds", seeds, "the experiment's seeds (its steering schedule's)");
  app.add_option("--tilt", tilts, "tilt laws KP:KD (m/rad, m s/rad)");
  app.add_option("--admittance", admittances, "admittance laws MASS:HZ (kg, Hz)");
  app.add_option("--design-s", design_s, "the reflex's design schedule's length (s); 0: no reflex")
      ->check(CLI::Range(0.0, 1e4));
  CLI11_PARSE(app, argc, argv);
  try {
    const ExperimentConfig file = load_experiment(config);
    if (!file.legs) throw std::invalid_argument(config + ": its plant is not a biped's");
    std::vector<Row> rows;
    auto row = [&rows](const std::string& name) -> Row& {
      for (Row& r : rows)
        if (r.name == name) return r;
      return rows.emplace_back(Row{name, {}});
    };
    for (const std::uint64_t seed : seeds) {
      const ExperimentConfig c = with_settings(
          file, {{"seed", seed}, {"steer_pushes", std::filesystem::absolute(steer_pushes).string()}});
      const TorsoConfig torso = experiment_torso(c);
      const double h = torso.step_s, weight = torso.total_mass() * torso.gravity;
      std::array<double, 3> limit{};
      for (int i = 0; i < 2; ++i) limit[i] = 0.85 * torso.actuator[kLateral[i]].stroke_m;
      auto run = [&](const std::string& name, const TorsoConfig& t, const Law& law) {
        row(name).falls.push_back(fall_pushes(run_on_steering(c, t, law)));
      };
      run("none", torso, [](const Measurement&) { return Command{}; });
      for (const std::string& g : tilts) {
        const auto [kp, kd] = pair_of(g);
        run("tilt " + g, torso, tilt_law(kp, kd, h, limit));
      }
      for (const std::string& g : admittances) {
        const auto [mass, hz] = pair_of(g);
        if (mass == 0 || !(hz > 0))
          throw std::invalid_argument("--admittance " + g + ": needs MASS != 0, HZ > 0");
        run("admittance " + g, torso, admittance_law(mass, hz, h, weight, limit));
      }
      const std::vector<Push> pushes = PushSchedule(steering_schedule(c)).pushes();
      if (design_s > 0) {
        PushScheduleConfig design = steering_schedule(c);
        design.seed += kLongReflexSeed;
        design.length_s = design_s;
        ReflexOptions options = c.reflex;
        options.period_s = c.schedule.propagation_period_s();
        ReflexController reflex(torso,
                                design_reflex(torso, PushSchedule(design).pushes(), design_s, options));
        run("reflex on these pushes", torso, [&reflex](const Measurement& m) { return reflex.command(m); });
      }
      const OracleController onset(torso, pushes, 0.0);
      const Law follow = [&onset](const Measurement& m) { return onset.command(m); };
      run("onset oracle, boards' path", torso, follow);
      TorsoConfig streamed = torso;
      streamed.command_path = CommandPath::kHold;
      run("onset oracle, streamed", streamed, follow);
      std::fprintf(stderr, "seed %llu done\n", static_cast<unsigned long long>(seed));
    }
    std::printf("| law | falls per seed (%s) | all | where none stood |\n|---|---|---|---|\n",
                [&] {
                  std::string s;
                  for (std::uint64_t seed : seeds) s += (s.empty() ? "" : ", ") + std::to_string(seed);
                  return s;
                }()
                    .c_str());
    const Row& none = rows.front();
    for (const Row& r : rows) {
      std::string per;
      std::size_t all = 0, worse = 0;
      for (std::size_t i = 0; i < r.falls.size(); ++i) {
        per += (i ? ", " : "") + std::to_string(r.falls[i].size());
        all += r.falls[i].size();
        for (int p : r.falls[i]) worse += none.falls[i].count(p) == 0;
      }
      std::printf("| %s | %s | %zu | %zu |\n", r.name.c_str(), per.c_str(), all, worse);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "causal_balance: %s\n", e.what());
    return 1;
  }
  return 0;
}
