// `robian run` end to end: the real binary on a short experiment, its three outputs read back.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/network_file.h"
#include "tests/app/cli_harness.h"

namespace robian {
namespace {

using testing::slurp;

const std::string kConfig = std::string(ROBIAN_TESTS) + "/app/short-experiment.json";
const std::string kSteerPushes = std::string(ROBIAN_TESTS) + "/app/short-steer-pushes.json";

class RunCli : public testing::CliTest {};

TEST_F(RunCli, WritesTheReportTheNetworkAndTheTrace) {
  const Result r = run("run --config " + kConfig + " --out " + path("out1"));
  ASSERT_EQ(r.status, 0) << r.err;
  // The summary: the learned controller beside none, the reflex and the oracle.
  for (const char* row :
       {"\nnone ", "\nlearned (paper) ", "\nreflex", "\noracle", "learned / reflex reduction"})
    EXPECT_NE(r.out.find(row), std::string::npos) << row << " in " << r.out;

  const auto report = nlohmann::json::parse(slurp(dir_ / "out1" / "report.json"));
  for (const char* key : {"reduction_rms_pct", "oracle_reduction_rms_pct", "reflex_reduction_rms_pct",
                          "fraction_of_reflex_reduction", "reflex", "steering", "baseline", "timing",
                          "deadline_misses", "rejected_steps", "seed", "settings", "speed"})
    EXPECT_TRUE(report.contains(key)) << key;
  for (const char* axis : {"x", "y", "z"}) {
    EXPECT_TRUE(report["reflex"]["rms_force_N"].contains(axis));
    EXPECT_TRUE(report["reflex"]["certificate"][axis].contains("lower_bound_N2s"));
  }
  EXPECT_TRUE(report["reflex"]["certified"].get<bool>()) << report["reflex"].dump(1);
  // No pushes on Y in the short schedule: no ratio to the reflex's (zero) reduction there.
  EXPECT_TRUE(report["fraction_of_reflex_reduction"]["y"].is_null());
  EXPECT_EQ(report["seed"], 3);
  EXPECT_EQ(report["scheduler"], "lockstep");
  EXPECT_EQ(report["settings"]["window"], 10);
  EXPECT_TRUE(report["modes"].contains("sensitivity"));

  // The network loads, with the experiment's shape.
  const NetworkDocument net = load_network(dir_ / "out1" / "network.json");
  EXPECT_EQ(net.spec.topology.size(), 14);

  // One header and one row per propagation step: 0.5 + 3 + 2 s at 10 ms.
  const std::string trace = slurp(dir_ / "out1" / "trace.csv");
  EXPECT_EQ(trace.rfind("time,stage,fx,fy,fz,mx,my,mz,out_x,out_y,out_z,target_x", 0), 0u);
  EXPECT_EQ(std::count(trace.begin(), trace.end(), '\n'), 1 + 550);
  // One row per learning iteration: the report's count.
  const std::string learning = slurp(dir_ / "out1" / "learning.csv");
  EXPECT_EQ(learning.rfind("time,iteration,outcome,learning,", 0), 0u);
  EXPECT_EQ(std::count(learning.begin(), learning.end(), '\n'),
            1 + report["learning"]["iterations"].get<long>())
      << report.dump(1).substr(0, 400);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out1" / "reference-reflex.csv"));  // not asked for
}

// --reference-traces: the references' steering runs as traces that overlay the learned
// controller's steering stage, written with the set, and gone with the next set without them.
TEST_F(RunCli, TheReferencesTracesOverlayTheSteeringStage) {
  ASSERT_EQ(run("run --config " + kConfig + " --out " + path("refs") + " --reference-traces --quiet").status,
            0);
  const std::string steer_start = "3.5000,2,";  // stand 0.5 s and learning 3 s
  for (const char* name : {"none", "reflex", "oracle"}) {
    const std::string t = slurp(dir_ / "refs" / ("reference-" + std::string(name) + ".csv"));
    EXPECT_EQ(std::count(t.begin(), t.end(), '\n'), 1 + 200) << name;  // 2 s of steering at 10 ms
    EXPECT_EQ(t.find('\n' + steer_start), t.find('\n')) << name << ": " << t.substr(0, 300);
  }
  const std::string learned = slurp(dir_ / "refs" / "trace.csv");
  EXPECT_NE(learned.find('\n' + steer_start), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "refs" / "references.partial"));
  ASSERT_EQ(run("run --config " + kConfig + " --out " + path("refs") + " --quiet").status, 0);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "refs" / "reference-none.csv"));
}

TEST_F(RunCli, OptionsOverrideTheFileAndTheSameSeedGivesTheSameNetwork) {
  ASSERT_EQ(
      run("run --config " + kConfig + " --out " + path("a") + " --seed 9 --eta 0.01 --window 20").status, 0);
  ASSERT_EQ(
      run("run --config " + kConfig + " --out " + path("b") + " --seed 9 --eta 0.01 --window 20").status, 0);
  const auto report = nlohmann::json::parse(slurp(dir_ / "a" / "report.json"));
  EXPECT_EQ(report["seed"], 9);
  EXPECT_EQ(report["settings"]["eta"], 0.01);
  EXPECT_EQ(report["settings"]["window"], 20);
  // The same network, and the same metadata but the time it was made.
  NetworkDocument na = load_network(dir_ / "a" / "network.json"),
                  nb = load_network(dir_ / "b" / "network.json");
  na.metadata.erase("created_at");
  nb.metadata.erase("created_at");
  EXPECT_EQ(serialize_network(na), serialize_network(nb));
  EXPECT_EQ(slurp(dir_ / "a" / "trace.csv"), slurp(dir_ / "b" / "trace.csv"));
}

// --set writes any key of the experiment file into the document that runs, after the named
// options; the report's experiment holds it.
TEST_F(RunCli, SetWritesAnyKeyOfTheFileIntoWhatRuns) {
  const Result r = run("run --config " + kConfig + " --out " + path("a") +
                       " --no-references --eta 0.01 --set learning.eta=0.002"
                       " --set learning.guard.trip_floor_N=2.5 --set reflex.saturations_N=[5,10]");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto report = nlohmann::json::parse(slurp(dir_ / "a" / "report.json"));
  EXPECT_EQ(report["experiment"]["learning"]["eta"], 0.002);  // --set comes after --eta
  EXPECT_EQ(report["experiment"]["learning"]["guard"]["trip_floor_N"], 2.5);
  EXPECT_EQ(report["experiment"]["reflex"]["saturations_N"], nlohmann::json({5, 10}));
}

// robian settings lists every key of the table, with its range and default; --config the values
// a file has; --markdown is docs/settings.md's table.
TEST_F(RunCli, SettingsListsTheKeysTheirRangesAndAFilesValues) {
  const Result all = run("settings");
  ASSERT_EQ(all.status, 0) << all.err;
  EXPECT_NE(all.out.find("learning.guard.trip_floor_N"), std::string::npos);
  EXPECT_NE(all.out.find("]0, 1000000]"), std::string::npos);
  EXPECT_NE(all.out.find("default: 0.5"), std::string::npos);
  const Result values = run("settings --config " + kConfig);
  ASSERT_EQ(values.status, 0) << values.err;
  const auto file = nlohmann::json::parse(slurp(kConfig));
  std::istringstream lines(values.out);
  bool seen = false;
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("learning.eta ", 0) == 0) {
      seen = true;
      EXPECT_NE(line.find(file["learning"]["eta"].dump()), std::string::npos) << line;
    }
  EXPECT_TRUE(seen);
  const Result markdown = run("settings --markdown");
  ASSERT_EQ(markdown.status, 0);
  EXPECT_NE(slurp(std::string(ROBIAN_TESTS) + "/../docs/settings.md").find(markdown.out), std::string::npos);
  const Result bad = run("settings --config " + path("missing.json"));
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.err.find("missing.json"), std::string::npos);
}

// Provenance: the report and the network say which tool made them, when, and from what: the
// experiment inline, the overrides written into it, which runs again unchanged from anywhere.
TEST_F(RunCli, TheReportSaysWhatRanAndItRunsAgainUnchanged) {
  ASSERT_EQ(run("run --config " + kConfig + " --out " + path("a") +
                " --seed 9 --eta 0.002 --learn-seconds 2 --no-trace")
                .status,
            0);
  auto report = nlohmann::json::parse(slurp(dir_ / "a" / "report.json"));
  EXPECT_EQ(report["created_by"].get<std::string>().rfind("robian 0.1.0 (commit ", 0), 0u)
      << report["created_by"];
  const std::string at = report["created_at"].get<std::string>();
  EXPECT_EQ(at.size(), 20u) << at;  // 2026-12-24T05:40:12Z
  EXPECT_EQ(at[10], 'T');
  EXPECT_EQ(at.back(), 'Z');
  EXPECT_TRUE(std::filesystem::path(report["config"].get<std::string>()).is_absolute()) << report["config"];
  const nlohmann::json& experiment = report["experiment"];
  EXPECT_EQ(experiment["format"], "robian-experiment");
  EXPECT_EQ(experiment["seed"], 9);
  EXPECT_EQ(experiment["learning"]["eta"], 0.002);
  EXPECT_EQ(experiment["stages"]["learn_s"], 2.0);
  EXPECT_TRUE(std::filesystem::path(experiment["plant"].get<std::string>()).is_absolute());

  const NetworkDocument net = load_network(dir_ / "a" / "network.json");
  EXPECT_EQ(nlohmann::json::parse(net.metadata.at("experiment")), experiment);
  EXPECT_EQ(net.metadata.at("seed"), "9");
  EXPECT_EQ(nlohmann::json::parse(net.metadata.at("created_by")), report["created_by"]);
  EXPECT_TRUE(net.metadata.count("created_at"));

  // The inline experiment, written elsewhere and run without options: the same figures.
  std::filesystem::create_directories(dir_ / "elsewhere");
  {
    std::ofstream f(dir_ / "elsewhere" / "again.json");
    f << experiment.dump(1);
  }
  ASSERT_EQ(
      run("run --config " + path("elsewhere/again.json") + " --out " + path("b") + " --no-trace").status, 0);
  auto again = nlohmann::json::parse(slurp(dir_ / "b" / "report.json"));
  for (auto* j : {&report, &again})
    for (const char* key : {"timing", "speed", "propagation_start_lateness_us", "created_at", "config"})
      j->erase(key);
  EXPECT_EQ(report, again) << nlohmann::json::diff(report, again).dump(1);
}

// A run writes its directory as a set: interrupted (SIGINT), the earlier run's report, network
// and trace stay whole, and the new trace is trace.csv.partial with a last line saying why.
TEST_F(RunCli, AnInterruptedRunLeavesTheEarlierSetWholeAndMarksItsPartialTrace) {
  ASSERT_EQ(run("run --config " + kConfig + " --out " + path("set") + " --quiet").status, 0);
  const std::string report = slurp(dir_ / "set" / "report.json"), trace = slurp(dir_ / "set" / "trace.csv");
  // The signal goes once the run has begun its trace (its handlers set before): a fixed delay
  // could come before them when the machine is loaded. 30 s at most, then the run is killed.
  const std::string partial_path = path("set") + "/trace.csv.partial";
  const std::string cmd = std::string(ROBIAN_CLI) + " run --config " + kConfig + " --out " + path("set") +
                          " --learn-seconds 200 --quiet 2>" + path("err") + " & pid=$!; i=0; while [ ! -e " +
                          partial_path +
                          " ] && [ $i -lt 600 ]; do sleep 0.05; i=$((i + 1)); done; "
                          "[ $i -lt 600 ] && kill -INT $pid || kill -KILL $pid; wait $pid";
  const int raw = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(raw));
  EXPECT_EQ(WEXITSTATUS(raw), 130) << slurp(dir_ / "err");
  EXPECT_NE(slurp(dir_ / "err").find("interrupted"), std::string::npos);
  EXPECT_EQ(slurp(dir_ / "set" / "report.json"), report);
  EXPECT_EQ(slurp(dir_ / "set" / "trace.csv"), trace);
  const std::string partial = slurp(dir_ / "set" / "trace.csv.partial");
  EXPECT_NE(partial.find("\n# interrupted"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "set" / "report.json.tmp"));
  // The next complete run replaces the set and leaves no partial trace.
  ASSERT_EQ(run("run --config " + kConfig + " --out " + path("set") + " --quiet").status, 0);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "set" / "trace.csv.partial"));
}

// A trace that can no longer be written (a full disk; here a file size limit, which fails the
// same writes with "File too large") stops the run at once with an error naming the file and the
// reason. The earlier set stays whole, and the partial trace ends at a whole row (or its whole
// "# failed" line), never in the middle of one.
TEST_F(RunCli, ATraceThatCannotBeWrittenStopsTheRunAndKeepsWholeRows) {
  ASSERT_EQ(run("run --config " + kConfig + " --out " + path("set") + " --quiet").status, 0);
  const std::string report = slurp(dir_ / "set" / "report.json"), trace = slurp(dir_ / "set" / "trace.csv");
  ASSERT_GT(trace.size(), 40000u);
  const std::string cmd = "ulimit -f 40; " + std::string(ROBIAN_CLI) + " run --config " + kConfig +
                          " --out " + path("set") + " --quiet 2>" + path("err");  // 40 blocks: 20 KiB
  const int raw = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(raw)) << "killed by a signal: " << raw;
  EXPECT_EQ(WEXITSTATUS(raw), 1);
  const std::string err = slurp(dir_ / "err");
  EXPECT_NE(err.find("trace.csv.partial: the trace could not be written completely (File too large)"),
            std::string::npos)
      << err;
  EXPECT_EQ(slurp(dir_ / "set" / "report.json"), report);
  EXPECT_EQ(slurp(dir_ / "set" / "trace.csv"), trace);
  const std::string partial = slurp(dir_ / "set" / "trace.csv.partial");
  ASSERT_FALSE(partial.empty());
  EXPECT_LE(partial.size(), 20480u);
  EXPECT_EQ(partial.back(), '\n');
  const auto commas = [](const std::string& line) { return std::count(line.begin(), line.end(), ','); };
  std::istringstream lines(partial);
  std::string header, line;
  std::getline(lines, header);
  EXPECT_EQ(header, trace.substr(0, trace.find('\n')));
  int rows = 0;
  while (std::getline(lines, line))
    if (line.rfind("# failed: ", 0) != 0) {
      EXPECT_EQ(commas(line), commas(header)) << "a cut row: " << line;
      ++rows;
    }
  EXPECT_GT(rows, 10);
}

// Output that cannot be written is an error, not a silent exit 0.
TEST_F(RunCli, AClosedOrFullStandardOutputIsAnError) {
  for (const std::string& args : {"run --config " + kConfig + " --out " + path("full") + " --quiet",
                                  "init --out " + path("n.json") + " --force"}) {
    const std::string cmd = std::string(ROBIAN_CLI) + " " + args + " >/dev/full 2>" + path("err");
    const int raw = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(raw));
    EXPECT_EQ(WEXITSTATUS(raw), 1) << args;
    EXPECT_NE(slurp(dir_ / "err").find("standard output: write error"), std::string::npos) << args;
  }
}

TEST_F(RunCli, SteerOnlyRunsAStoredNetworkFrozen) {
  ASSERT_EQ(run("run --config " + kConfig + " --out " + path("learned")).status, 0);
  const Result r = run("run --config " + kConfig + " --out " + path("steer") + " --network " +
                       path("learned/network.json") + " --steer-only");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto learned = nlohmann::json::parse(slurp(dir_ / "learned" / "report.json"));
  const auto steer = nlohmann::json::parse(slurp(dir_ / "steer" / "report.json"));
  EXPECT_TRUE(steer["steer_only"].get<bool>());
  EXPECT_EQ(steer["learning"]["applied"], 0);
  EXPECT_EQ(steer["steering"], learned["steering"]);  // the same stage, the same bits
  // The stored network comes back unchanged.
  EXPECT_EQ(load_network(dir_ / "steer" / "network.json").parameters,
            load_network(dir_ / "learned" / "network.json").parameters);

  // On a steering schedule of another kind (pushes along Y only): X and Z are left quiet, and the
  // report names the file it drew from.
  const Result other = run("run --config " + kConfig + " --out " + path("other") + " --network " +
                           path("learned/network.json") + " --steer-only --steer-pushes " + kSteerPushes);
  ASSERT_EQ(other.status, 0) << other.err;
  const auto moved = nlohmann::json::parse(slurp(dir_ / "other" / "report.json"));
  EXPECT_LT(moved["baseline"]["rms_force_N"]["x"].get<double>(),
            0.5 * steer["baseline"]["rms_force_N"]["x"].get<double>());
  EXPECT_GT(moved["baseline"]["rms_force_N"]["y"].get<double>(),
            steer["baseline"]["rms_force_N"]["y"].get<double>());
  EXPECT_EQ(std::filesystem::path(moved["experiment"]["steer_pushes"].get<std::string>()).filename(),
            "short-steer-pushes.json");
}

TEST_F(RunCli, BadOptionsAndFilesAreNamedAndNothingRuns) {
  struct Case {
    std::string args, message;
    int status;
  };
  const std::vector<Case> cases = {
      {"run --config " + kConfig + " --out " + path("x") + " --eta 0", "--eta 0: must be > 0", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --window 0",
       "--window 0: must lie in [1, 10000]", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --window 41", "larger than the history", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --learn-seconds -1", "--learn-seconds -1", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --error-mode magic", "unknown error mode", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --steer-only", "--steer-only needs --network",
       2},
      {"run --config " + kConfig + " --out " + path("x") + " --lockstep --realtime", "exclude each other", 2},
      {"run --config " + path("missing.json") + " --out " + path("x"), "missing.json", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --network " + path("missing.json"),
       "missing.json", 1},
      {"run --out " + path("x"), "--config", 2},  // a usage error (docs/cli.md)
      {"run --config " + kConfig + " --out " + path("x") + " --bogus", "--bogus", 2},
      {"run --config " + kConfig + " --out " + path("x") + " --eta fast", "--eta", 1},
      // The file's ranges hold for the options too.
      {"run --config " + kConfig + " --out " + path("x") + " --eta 1e308", "--eta 1e+308: must be <= 1000",
       1},
      {"run --config " + kConfig + " --out " + path("x") + " --learn-seconds 1e12", "--learn-seconds 1e+12",
       1},
      // Seeds are whole numbers of at most 2^53, never wrapped.
      {"run --config " + kConfig + " --out " + path("x") + " --seed -1", "a seed is a whole number", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --seed 18446744073709551616",
       "a seed is a whole number", 1},
      {"init --out " + path("n.json") + " --seed 9007199254740993", "a seed is a whole number", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --steer-pushes " + path("missing.json"),
       "steer_pushes (", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --steer-pushes " + kConfig, "steer_pushes (", 1},
      // --set: a key of the table, a value the file's reader takes, the option named.
      {"run --config " + kConfig + " --out " + path("x") + " --set learning.guard.trip_flor_N=1",
       "--set learning.guard.trip_flor_N: not a key of the experiment file", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --set learning.guard.trip_above",
       "expected KEY=VALUE", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --set learning.guard=1", "an object", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --set learning.guard.trip_above=0",
       "--set learning.guard.trip_above=0: must be > 0", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --set learning.guard.trip_floor_N=high",
       "--set learning.guard.trip_floor_N=", 1},
      {"run --config " + kConfig + " --out " + path("x") + " --reference-traces --no-references",
       "--reference-traces needs the references", 1},
      {"run --config " + kConfig + " --out " + path("x") +
           " --plant link --board 127.0.0.1:9 --reference-traces",
       "--reference-traces: over the link", 1},
  };
  for (const Case& c : cases) {
    const Result r = run(c.args);
    EXPECT_EQ(r.status, c.status) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\nstderr: " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir_ / "x" / "report.json")) << c.args;
  }
}

}  // namespace
}  // namespace robian
