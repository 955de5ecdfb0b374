// robian run --config EXPERIMENT.json --out DIR [--lockstep | --realtime] [--seed N] [--eta X]
//            [--window N] [--learn-seconds S] [--steer-seconds S] [--stand-seconds S]
//            [--error-mode M] [--set KEY=VALUE ...] [--network NET.json --steer-only]
//
// Runs the paper's experiment headless and writes DIR/report.json, DIR/network.json and
// DIR/trace.csv (docs/cli.md, docs/experiment.md).
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "app/robian/commands.h"
#include "app/support/provenance.h"
#include "base/format.h"
#include "base/text_file.h"
#include "engine/network_file.h"
#include "plant/link/link_plant.h"
#include "runtime/board_plant.h"
#include "runtime/experiment.h"
#include "runtime/experiment_keys.h"
#include "runtime/references.h"

namespace robian::cli {
namespace {

struct RunOptions {
  std::string config, out, network, plant = "sim", board, key, rearm;
  bool lockstep = false, realtime = false, steer_only = false, quiet = false, reference_curves = false,
       no_references = false, no_trace = false, single_thread = false, yardsticks = false,
       identify_delay = false, identify_loop = false, board_pushes = false, reference_traces = false;
  std::optional<std::uint64_t> seed;
  std::optional<double> eta, learn_seconds, steer_seconds, stand_seconds;
  std::optional<int> window;
  std::optional<std::string> error_mode, steer_pushes;
  std::vector<std::string> set;  // --set KEY=VALUE, in order
};

// --set KEY=VALUE: any key of the experiment file (robian settings lists them), its value JSON
// ("0.002", "[1, 2, 3]", "true", "null") or, when it is not JSON, the text itself.
std::pair<std::string, nlohmann::json> parse_set(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::invalid_argument(cat("--set ", text, ": expected KEY=VALUE (robian settings lists the keys)"));
  const std::string key = text.substr(0, eq), value = text.substr(eq + 1);
  const ExperimentKey* k = find_experiment_key(key);
  if (!k)
    throw std::invalid_argument(
        cat("--set ", key, ": not a key of the experiment file (robian settings lists them)"));
  if (k->kind == KeyKind::kObject)
    throw std::invalid_argument(cat("--set ", key, ": an object; set its keys one by one"));
  nlohmann::json v = nlohmann::json::parse(value, nullptr, false);
  if (v.is_discarded()) v = value;
  return {key, std::move(v)};
}

// A one-line progress bar on a terminal; nothing when stderr is not one.
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled && isatty(STDERR_FILENO)) {}
  void show(const std::string& stage, double fraction) {
    if (!enabled_) return;
    const int width = 30, filled = static_cast<int>(fraction * width + 0.5);
    std::fprintf(stderr, "\r%-24s [%s%s] %3.0f%%", stage.c_str(), std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), 100.0 * fraction);
    std::fflush(stderr);
  }
  void done() {
    if (enabled_) std::fprintf(stderr, "\r%78s\r", "");
  }

 private:
  bool enabled_;
};

// The options that set one of the experiment file's settings, by its key path.
ExperimentConfig with_options(const ExperimentConfig& file, const RunOptions& o) {
  Settings settings;
  std::vector<std::pair<std::string, std::string>> names;  // key path -> option
  auto set = [&](const char* option, const char* key, const auto& value) {
    if (!value) return;
    settings.emplace_back(key, *value);
    names.emplace_back(key, option);
  };
  set("--seed", "seed", o.seed);
  set("--eta", "learning.eta", o.eta);
  set("--window", "learning.window", o.window);
  set("--learn-seconds", "stages.learn_s", o.learn_seconds);
  set("--steer-seconds", "stages.steer_s", o.steer_seconds);
  set("--stand-seconds", "stages.stand_s", o.stand_seconds);
  set("--error-mode", "error.mode", o.error_mode);
  // The file's paths are its own directory's; the option's, the working directory's.
  set("--steer-pushes", "steer_pushes",
      o.steer_pushes ? std::optional(std::filesystem::absolute(*o.steer_pushes).string()) : std::nullopt);
  // A compared mode that is now the primary one compares nothing: none, as the reader would take it.
  if (o.error_mode && file.compare_mode && to_string(*file.compare_mode) == *o.error_mode)
    settings.emplace_back("error.compare_with", nullptr);
  set("--identify-delay", "error.model.identify_delay",
      o.identify_delay ? std::optional<bool>(true) : std::nullopt);
  set("--identify-loop", "error.model.identify_loop",
      o.identify_loop ? std::optional<bool>(true) : std::nullopt);
  for (const std::string& text : o.set) {  // after the named options: the last word is --set's
    auto [key, value] = parse_set(text);
    names.emplace_back(key, cat("--set ", key, "="));
    settings.emplace_back(std::move(key), std::move(value));
  }
  try {
    return with_settings(file, settings);
  } catch (const std::exception& e) {
    // The reader names the key ("paper.json: learning.eta: 0: must be > 0"): the option it was.
    const std::string what = e.what();
    for (const auto& [key, option] : names)
      if (const auto at = what.find(": " + key + ": "); at != std::string::npos)
        throw std::invalid_argument(option + (option.back() == '=' ? "" : " ") +
                                    what.substr(at + key.size() + 4));
    throw;
  }
}

std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted.store(true); }

int run_run(const RunOptions& o) {
  if (o.lockstep && o.realtime) {
    std::cerr << "robian run: --lockstep and --realtime exclude each other\n";
    return 2;
  }
  if (o.steer_only && o.network.empty()) {
    std::cerr << "robian run: --steer-only needs --network NET.json\n";
    return 2;
  }
  // Everything is read and checked before anything runs or is written. The options that set a
  // setting are the file's keys, written into its document and read again by the file's reader:
  // one set of checks and ranges (docs/experiment.md), its errors told by the option's name.
  const ExperimentConfig config = with_options(load_experiment(o.config), o);
  ExperimentOptions options;
  options.realtime = o.realtime;
  options.reference_curves = o.reference_curves;
  options.references = !o.no_references;
  options.yardsticks = o.yardsticks;
  options.single_thread = o.single_thread;
  if (o.single_thread && o.realtime)
    throw std::invalid_argument(
        "--single-thread goes with --lockstep: a real-time run has its tasks' threads");
  if (o.no_references && o.reference_curves)
    throw std::invalid_argument("--reference-curves needs the references: drop --no-references");
  if (o.reference_traces && o.no_references)
    throw std::invalid_argument("--reference-traces needs the references: drop --no-references");
  if (o.reference_traces && o.plant == "link" && !o.board_pushes)
    throw std::invalid_argument(
        "--reference-traces: over the link the references run only on the experiment's pushes "
        "(--board-pushes)");
  if (o.plant != "sim" && o.plant != "link")
    throw std::invalid_argument(cat("--plant ", o.plant, ": expected sim or link"));
  if ((o.plant == "link") != !o.board.empty())
    throw std::invalid_argument("--plant link needs --board ADDRESS:PORT, and --board needs --plant link");
  if (!o.rearm.empty() && o.plant != "link") throw std::invalid_argument("--rearm goes with --plant link");
  if (o.board_pushes && o.plant != "link")
    throw std::invalid_argument("--board-pushes goes with --plant link");
  if (o.plant == "link") {
    if (!o.realtime) throw std::invalid_argument("--plant link runs in real time only: add --realtime");
    BoardChoice board{o.board, o.key};
    if (!o.rearm.empty()) board.rearm = parse_rearm_policy(o.rearm);  // --rearm stop: unattended
    board.client_pushes = options.plant_takes_pushes = o.board_pushes;
    options.plant_factory = board_plant_factory(config, board);
  }
  if (!o.network.empty()) {
    NetworkDocument doc = load_network(o.network);
    check_network_shape(doc, config.controller.spec, o.network);
    if (o.steer_only)
      options.steer_network = doc.parameters;
    else
      options.initial_network = doc.parameters;
  }
  // The run writes as a set: the trace goes to trace.csv.partial while it runs, and trace.csv,
  // network.json and report.json (last: it says the set is complete) replace an earlier run's only
  // once this one has finished. Interrupted or failed, the earlier set stays whole beside the
  // partial trace, which ends with a line saying why.
  const std::filesystem::path out = o.out;
  std::filesystem::create_directories(out);
  const std::filesystem::path partial = out / "trace.csv.partial";
  const std::filesystem::path learning_partial = out / "learning.csv.partial";
  const std::filesystem::path references_partial = out / "references.partial";
  if (!o.no_trace) {
    options.trace_csv = partial;
    options.learning_csv = learning_partial;
  }
  if (o.reference_traces) {
    std::filesystem::create_directories(references_partial);
    options.reference_traces = references_partial;
  }
  ProgressBar bar(!o.quiet);
  options.progress = [&bar](const std::string& stage, double fraction) { bar.show(stage, fraction); };
  g_interrupted.store(false);
  options.stop = &g_interrupted;
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  // The line is added whole or not at all: false when it could not be (the disk that cut the
  // trace is still full), and the trace then ends at its last whole row.
  auto mark = [&](const std::filesystem::path& file, const std::string& why) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(file, ec);
    std::ofstream f(file, std::ios::app);
    f << "# " << why << "\n";
    f.close();
    if (!f.fail()) return true;
    if (!ec) std::filesystem::resize_file(file, size, ec);
    return false;
  };
  auto mark_partial = [&](const std::string& why) {
    if (std::filesystem::exists(learning_partial)) mark(learning_partial, why);
    return mark(partial, why);
  };
  ExperimentReport report;
  try {
    report = run_experiment(config, options);
  } catch (const ExperimentInterrupted&) {
    bar.done();
    if (o.no_trace) {
      std::cerr << "robian run: interrupted; an earlier run's files in " << out.string()
                << " are untouched\n";
      return 130;
    }
    mark_partial("interrupted: the run was stopped by a signal before it finished");
    std::cerr << "robian run: interrupted; " << partial.string()
              << " holds the trace so far; an earlier run's files in " << out.string() << " are untouched\n";
    return 130;
  } catch (const std::exception& e) {
    bar.done();
    if (std::filesystem::exists(partial) && !mark_partial(cat("failed: ", e.what())))
      std::cerr << "robian run: " << partial.string()
                << " holds the trace so far, to its last whole row, without the line saying why it ends\n";
    throw;
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  bar.done();

  NetworkDocument net;
  net.spec = report.config.controller.spec;
  net.parameters = report.primary.network;
  app::stamp(net, "robian", report.config.document, report.config.seed);
  net.metadata["error_mode"] = nlohmann::json(std::string(to_string(report.primary.mode))).dump();
  nlohmann::json j = report.to_json();
  j.update(app::created("robian"));
  if (std::filesystem::exists(partial)) std::filesystem::rename(partial, out / "trace.csv");
  if (std::filesystem::exists(learning_partial))
    std::filesystem::rename(learning_partial, out / "learning.csv");
  if (o.no_trace) {  // an earlier run's: not of this set
    std::filesystem::remove(out / "trace.csv");
    std::filesystem::remove(out / "learning.csv");
  }
  for (const char* name : {"none", "reflex", "oracle"}) {
    const std::filesystem::path done = reference_trace_path(out, name);
    if (o.reference_traces && std::filesystem::exists(reference_trace_path(references_partial, name)))
      std::filesystem::rename(reference_trace_path(references_partial, name), done);
    else
      std::filesystem::remove(done);  // an earlier run's
  }
  if (o.reference_traces) std::filesystem::remove(references_partial);
  save_network(out / "network.json", net);
  write_text_file(out / "report.json", j.dump(2) + "\n");

  for (const auto& w : report.primary.warnings) std::cerr << "robian run: warning: " << w << "\n";
  if (report.references) {
    // The steering stage beside the three references: RMS force and its reduction vs none.
    std::printf("steering (%g s)       RMS force N: X       Y       Z    reduction: X       Y       Z\n",
                report.config.steer_s);
    for (const SummaryRow& row : summary_rows(j)) {
      std::printf("%-26s %7.3f %7.3f %7.3f", row.name.c_str(), row.rms[0], row.rms[1], row.rms[2]);
      if (row.reduction_pct)
        std::printf("   %6.1f %% %6.1f %% %6.1f %%", (*row.reduction_pct)[0], (*row.reduction_pct)[1],
                    (*row.reduction_pct)[2]);
      std::printf("\n");
    }
    const std::vector<SummaryRow> rows = summary_rows(j);
    if (!rows.empty() && rows.front().balance) {  // a robot with feet: how each stood
      std::printf("steering balance            falls  first fall s  min margin mm  lifted s  sliding s\n");
      for (const SummaryRow& row : rows)
        if (const auto& b = row.balance)
          std::printf("%-26s %6llu  %12s  %13.1f  %8.2f  %9.2f\n", row.name.c_str(),
                      static_cast<unsigned long long>(b->falls),
                      b->first_fall_s < 0 ? "-" : cat(b->first_fall_s).c_str(), 1e3 * b->min_margin_m,
                      b->lifted_s, b->sliding_s);
    }
    const auto& fr = j["fraction_of_reflex_reduction"];
    auto ratio = [](const nlohmann::json& v) {
      char text[32];
      std::snprintf(text, sizeof text, "%.2f", v.is_null() ? 0.0 : v.get<double>());
      return v.is_null() ? std::string("-") : std::string(text);
    };
    std::printf("learned / reflex reduction: X %s, Y %s, Z %s\n", ratio(fr["x"]).c_str(),
                ratio(fr["y"]).c_str(), ratio(fr["z"]).c_str());
    for (const char* name : {"reflex_long", "onset_oracle"})
      if (const std::string key = cat("fraction_of_", name, "_reduction"); j.contains(key))
        std::printf("learned / %s reduction: X %s, Y %s, Z %s\n", name, ratio(j[key]["x"]).c_str(),
                    ratio(j[key]["y"]).c_str(), ratio(j[key]["z"]).c_str());
    for (const auto& w : j["reference_warnings"]) std::printf("note: %s\n", w.get<std::string>().c_str());
    if (report.primary.link) std::printf("%s\n", report.primary.link->status.c_str());
  } else {
    const auto& rms = j["steering"]["rms_force_N"];
    std::printf("steering RMS force%s: X %.2f N, Y %.2f N, Z %.2f N (no references: %s)\n",
                report.primary.link ? " over the link" : "", rms["x"].get<double>(), rms["y"].get<double>(),
                rms["z"].get<double>(),
                report.primary.link && !report.primary.link->experiment_pushes ? "the board's pushes"
                                                                               : "--no-references");
    if (report.primary.link) std::printf("%s\n", report.primary.link->status.c_str());
  }
  if (report.compared) {
    const auto& cm = j["modes"][std::string(to_string(report.compared->mode))]["reduction_rms_pct"];
    std::printf("with the %s error mode: X %.1f %%, Y %.1f %%, Z %.1f %%\n",
                std::string(to_string(report.compared->mode)).c_str(), cm["x"].get<double>(),
                cm["y"].get<double>(), cm["z"].get<double>());
  }
  // The Fig. 10 table: each task's duration.
  std::printf("%-16s %8s %10s %10s %10s\n", "task", "count", "mean us", "p99 us", "max us");
  for (const char* task : {"propagation", "wait_photograph", "photograph", "backprop_costs", "gradient",
                           "wait_update", "update", "replay"}) {
    const auto& t = j["timing"][task];
    std::printf("%-16s %8llu %10.2f %10.2f %10.2f\n", task, t["count"].get<unsigned long long>(),
                t["mean_us"].get<double>(), t["p99_us"].get<double>(), t["max_us"].get<double>());
  }
  std::printf("deadline misses %llu, overruns %llu\n", j["deadline_misses"].get<unsigned long long>(),
              j["overruns"].get<unsigned long long>());
  std::printf("%.0f s simulated in %.2f s (%.0fx real time); wrote %s/report.json, network.json%s\n",
              report.simulated_s, report.wall_s, report.wall_s > 0 ? report.simulated_s / report.wall_s : 0.0,
              o.out.c_str(), o.no_trace ? "" : ", trace.csv, learning.csv");
  return 0;
}

}  // namespace

Runner add_run_command(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* run = app.add_subcommand("run", "Run the paper's experiment headless (learning, then steering)");
  run->add_option("--config", o->config, "experiment file (resources/experiments/paper.json)")->required();
  run->add_option("--out", o->out, "directory for report.json, network.json, trace.csv and learning.csv")
      ->required();
  run->add_flag("--lockstep", o->lockstep, "one thread, virtual clock, deterministic (the default)");
  run->add_flag("--realtime", o->realtime,
                "the tasks' threads on the monotonic clock (and the torso's own), at the paper's periods");
  run->add_option("--seed", o->seed, "seed of the network, the push schedules and the sensor noise")
      ->check(kSeed);
  run->add_option("--eta", o->eta, "learning step eta");
  run->add_option("--window", o->window, "W_T, the window of stored states");
  run->add_option("--learn-seconds", o->learn_seconds, "length of the learning stage");
  run->add_option("--steer-seconds", o->steer_seconds, "length of each steering run");
  run->add_option("--stand-seconds", o->stand_seconds, "standing still before learning");
  run->add_option("--error-mode", o->error_mode, "paper, sensitivity or closed_loop");
  run->add_option("--steer-pushes", o->steer_pushes,
                  "the steering stage's kind of push schedule (resources/pushes/biped-toppling.json), "
                  "instead of the learning stage's");
  run->add_option("--set", o->set,
                  "KEY=VALUE: set any key of the experiment file (robian settings lists them, with "
                  "their ranges), e.g. --set learning.guard.trip_above=5; may be repeated");
  run->add_option("--network", o->network,
                  "start learning from this stored network (or, with --steer-only, steer with it)");
  run->add_flag("--steer-only", o->steer_only, "no learning: steer with --network frozen");
  run->add_option("--plant", o->plant, "sim (the ODE torso) or link (a board over UDP)")
      ->capture_default_str();
  run->add_option("--board", o->board,
                  "with --plant link: the board's ADDRESS:PORT (robian-board, or the robot)");
  run->add_option("--key", o->key, "with --plant link: the pre-shared key file");
  run->add_option("--rearm", o->rearm,
                  "with --plant link: re-arm the board after a hold (hold, the default), also after a "
                  "safe stop (stop), or never (manual)");
  run->add_flag("--board-pushes", o->board_pushes,
                "with --plant link: push the board on the experiment's schedules (robian-board "
                "--client-pushes), and run the references beside it as in simulation");
  run->add_flag("--quiet", o->quiet, "no progress bar");
  run->add_flag("--no-trace", o->no_trace,
                "write no trace.csv and learning.csv (report.json and network.json only)");
  run->add_flag("--reference-traces", o->reference_traces,
                "also write the references' steering runs as traces: reference-none.csv, "
                "reference-reflex.csv, reference-oracle.csv");
  run->add_flag("--single-thread", o->single_thread,
                "run the references after the learned controller, not beside it: one core (sweeps)");
  run->add_flag("--no-references", o->no_references,
                "run the learned controller alone, without none, the reflex and the oracle beside it");
  run->add_flag(
      "--yardsticks", o->yardsticks,
      "also run reflex_long and the onset oracle beside the references (about 3 s more of their thread)");
  run->add_flag(
      "--identify-delay", o->identify_delay,
      "identify the loop model's command delay while standing (a small excitation), then learn with it");
  run->add_flag(
      "--identify-loop", o->identify_loop,
      "identify the delay and each axis's loop bandwidth and moving mass while standing, then learn "
      "with them: a plant the torso file does not describe");
  run->add_flag(
      "--reference-curves", o->reference_curves,
      "also run none, the reflex and the oracle on the learning schedule (learning_curve.references)");
  return [run, o]() -> int {
    if (!run->parsed()) return -1;
    return run_run(*o);
  };
}

}  // namespace robian::cli
