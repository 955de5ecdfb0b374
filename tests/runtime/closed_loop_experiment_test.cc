// The closed-loop learning mode in the experiment (resources/experiments/improved*.json): what it
// reaches on seeds it was not tuned on (1-5 were used for tuning), with a model of the loop 30 %
// off, and the fallback guard. Every threshold sits below the worst figure measured on the same
// seeds (docs/experiment.md, "Closed-loop learning", has the measurements). Also the trip, the
// stronger yardsticks and identification in the experiment. Replay's: replay_experiment_test.cc.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "runtime/experiment.h"
#include "tests/runtime/improved_experiment.h"

namespace robian {
namespace {

using testing_improved::improved;
using testing_improved::reductions;
using testing_improved::run;

struct Claim {
  const char* file;
  double min_xz_pct;     // every seed, X and Z
  double min_y_pct;      // every seed
  double min_mean_frac;  // mean over the seeds of learned / reflex reduction, X and Z each
};

class ImprovedExperiment : public testing::TestWithParam<Claim> {};

// Measured, seeds 11-14: default X 12.8-21.1 %, Z 6.9-24.0 %, Y 2.6-8.4 %, mean fractions of the
// reflex 0.80 (X) and 0.78 (Z); small X 3.0-7.4 %, Z 5.2-6.3 %, Y 0.5-5.8 %, 0.73 and 0.78.
TEST_P(ImprovedExperiment, LearnsOnSeedsItWasNotTunedOn) {
  const Claim claim = GetParam();
  const ExperimentConfig c = improved(claim.file);
  std::array<double, 3> fraction_sum{};
  const std::array<std::uint64_t, 4> seeds{11, 12, 13, 14};
  for (std::uint64_t seed : seeds) {
    const ExperimentReport r = run(c, seed);
    const auto learned = reductions(r);
    std::array<double, 3> reflex{};
    for (int a = 0; a < 3; ++a) reflex[a] = reduction_pct(r.none.rms[a], r.reflex.rms[a]);
    std::printf("%s seed %llu: learned X %.1f Y %.1f Z %.1f %%, reflex X %.1f Z %.1f %%\n", claim.file,
                static_cast<unsigned long long>(seed), learned[0], learned[1], learned[2], reflex[0],
                reflex[2]);
    EXPECT_GE(learned[0], claim.min_xz_pct) << "seed " << seed;
    EXPECT_GE(learned[2], claim.min_xz_pct) << "seed " << seed;
    EXPECT_GE(learned[1], claim.min_y_pct) << "seed " << seed;
    EXPECT_EQ(r.primary.rejected, 0u);
    for (int a : {0, 2}) fraction_sum[a] += learned[a] / reflex[a];
  }
  for (int a : {0, 2}) EXPECT_GE(fraction_sum[a] / seeds.size(), claim.min_mean_frac) << "axis " << a;
}

INSTANTIATE_TEST_SUITE_P(Scenarios, ImprovedExperiment,
                         testing::Values(Claim{"improved-online.json", 5.0, -2.0, 0.65},
                                         Claim{"improved-small-online.json", 2.0, -1.0, 0.6}),
                         [](const testing::TestParamInfo<Claim>& param) {
                           return std::string(param.index == 0 ? "default" : "small");
                         });

// Measured, seeds 11-12: mass +30 % and bandwidth -30 %: X 14.6-17.1 %, Z 7.6-16.7 %; mass -30 %
// and bandwidth +30 %: X 14.6-17.6 %, Z 20.0-22.1 %.
TEST(ClosedLoopModelError, LearningWithAModelThirtyPercentOffStillLowersTheForces) {
  for (const auto& [mass, bandwidth] : {std::pair{1.3, 0.7}, std::pair{0.7, 1.3}}) {
    ExperimentConfig c = improved("improved-online.json");
    c.model_mass_scale = mass;
    c.model_bandwidth_scale = bandwidth;
    for (std::uint64_t seed : {11u, 12u}) {
      const auto learned = reductions(run(c, seed));
      std::printf("model mass x%.1f, bandwidth x%.1f, seed %llu: X %.1f Y %.1f Z %.1f %%\n", mass, bandwidth,
                  static_cast<unsigned long long>(seed), learned[0], learned[1], learned[2]);
      EXPECT_GE(learned[0], 5.0);
      EXPECT_GE(learned[2], 5.0);
    }
  }
}

// The paper's settings on the default scenario make the controller far worse than none from the
// first window (learning-stage RMS on X about 19.5 N against about 2.5 N uncontrolled, seed 11):
// with the guard, nothing is ever better than the limit, so it holds the masses at neutral.
TEST(FallbackGuard, HoldsAtNeutralWhenNothingWasBetterThanNone) {
  ExperimentConfig c = load_experiment(std::string(ROBIAN_RESOURCES) + "/experiments/paper.json");
  c.compare_mode.reset();
  c.learn_s = 40.0;
  const ExperimentReport without = run(c, 11);
  c.controller.guard_window_s = 10.0;
  c.controller.guard_revert_above = 1.5;
  const ExperimentReport with = run(c, 11);
  EXPECT_EQ(without.primary.guard_windows, 0u);
  EXPECT_EQ(with.primary.guard_holds, 1u);
  EXPECT_GT(with.primary.guard_held_steps, 2500u);  // the 30 s after the first window
  // After the first window the learning stage is at the no-control level, not 8 times above it.
  const auto& w = with.primary.curve_rms[0];
  const auto& wo = without.primary.curve_rms[0];
  ASSERT_EQ(w.size(), wo.size());
  for (std::size_t i = 1; i < w.size(); ++i) EXPECT_LT(w[i], 0.3 * wo[i]) << "window " << i;
  // Learning ended holding: the steering holds too, at the no-control level, and says so.
  EXPECT_TRUE(with.primary.guard_held_at_end);
  EXPECT_FALSE(without.primary.guard_held_at_end);
  for (int axis = 0; axis < 3; ++axis)
    EXPECT_NEAR(with.primary.steering.rms[axis], with.none.rms[axis], 0.02 * with.none.rms[axis] + 0.01);
  EXPECT_FALSE(with.primary.warnings.empty());
}

// A tight limit (no worse than none at all) makes the guard act on improved-online.json: reverts to the
// best set, or holds; at the file's 1.5 it never acted on seeds 11-14.
TEST(FallbackGuard, ATightLimitActsAndTheFilesLimitDoesNot) {
  ExperimentConfig c = improved("improved-online.json");
  c.learn_s = 60.0;
  const ExperimentReport loose = run(c, 11);
  EXPECT_GT(loose.primary.guard_windows, 0u);
  EXPECT_EQ(loose.primary.guard_reverts + loose.primary.guard_holds, 0u);
  c.controller.guard_revert_above = 0.5;
  const ExperimentReport tight = run(c, 11);
  EXPECT_GT(tight.primary.guard_reverts + tight.primary.guard_holds, 0u);
}

TEST(ImprovedFile, BadLearningKeysNameTheField) {
  const std::string dir = testing::TempDir();
  auto write = [&](const std::string& name, const std::string& from, const std::string& to) {
    std::string text;
    {
      std::FILE* f = std::fopen((std::string(ROBIAN_RESOURCES) + "/experiments/improved.json").c_str(), "r");
      char buf[4096];
      std::size_t got;
      while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, got);
      std::fclose(f);
    }
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    for (const char* rel : {"\"../plant/", "\"../pushes/"}) {
      const auto p = text.find(rel);
      text.replace(p, 4, "\"" + std::string(ROBIAN_RESOURCES) + "/");
    }
    const std::string path = dir + "/" + name;
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fwrite(text.data(), 1, text.size(), f);
    std::fclose(f);
    return path;
  };
  auto message = [](const std::string& path) {
    try {
      load_experiment(path);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(message(write("a.json", "\"normalized\"", "\"adam\"")).find("learning.step_rule"),
            std::string::npos);
  EXPECT_NE(message(write("b.json", "\"push_estimate\"", "\"pushes\"")).find("network.force_input"),
            std::string::npos);
  EXPECT_NE(message(write("c.json", "\"scaled\"", "\"xavier\"")).find("network.init.rule"),
            std::string::npos);
  EXPECT_NE(message(write("d.json", "\"closed_loop\"", "\"closed\"")).find("error.mode"), std::string::npos);
  EXPECT_NE(message(write("e.json", "\"revert_above\": 1.5", "\"revert_above\": -1")).find("revert_above"),
            std::string::npos);
  EXPECT_NE(
      message(write("f.json", "\"position_cost\": 0.03", "\"position_cost\": -0.1")).find("position_cost"),
      std::string::npos);
  EXPECT_NE(message(write("g.json", "\"gain\": 1.0", "\"gain\": 1e9")).find("gain"), std::string::npos);
  EXPECT_NE(
      message(write("h.json", "\"eta_decay_s\": 20.0", "\"eta_decay_s\": \"soon\"")).find("eta_decay_s"),
      std::string::npos);
}

}  // namespace
}  // namespace robian

namespace robian {
namespace {  // reflex_long and the onset oracle beside the in-sample reflex, and the warnings a reader needs.
TEST(StrongerYardstick, ReflexLongAndTheOnsetOracleAreReportedWithTheirWarnings) {
  ExperimentConfig c = improved("improved.json");
  c.learn_s = 5.0;
  c.steer_s = 10.0;  // the first 10 s of steering push X only: Y and Z sit at the noise floor
  c.reseed(11);
  ExperimentOptions o;
  EXPECT_FALSE(run_experiment(c, o).reflex_long) << "off unless asked";
  o.yardsticks = true;
  const ExperimentReport r = run_experiment(c, o);
  ASSERT_TRUE(r.reflex_long && r.onset_oracle);
  const double none = r.none.rms[0];
  const double reflex = reduction_pct(none, r.reflex.rms[0]),
               reflex_long = reduction_pct(none, r.reflex_long->rms[0]);
  const double onset = reduction_pct(none, r.onset_oracle->rms[0]),
               oracle = reduction_pct(none, r.oracle.rms[0]);
  std::printf("X: reflex %.1f %%, reflex_long %.1f %%, onset oracle %.1f %%, oracle %.1f %%\n", reflex,
              reflex_long, onset, oracle);
  EXPECT_GT(reflex_long, 5.0);
  EXPECT_GT(onset, std::max(reflex, reflex_long));  // the causal ceiling
  EXPECT_LT(onset, oracle);                         // the oracle knows what is to come
  const nlohmann::json j = r.to_json();
  for (const char* key : {"reflex_long", "onset_oracle", "reflex_long_reduction_rms_pct",
                          "fraction_of_reflex_long_reduction", "fraction_of_onset_oracle_reduction"})
    EXPECT_TRUE(j.contains(key)) << key;
  const auto warnings = reference_warnings(r);
  const auto has = [&](const std::string& text) {
    return std::any_of(warnings.begin(), warnings.end(),
                       [&](const std::string& w) { return w.find(text) != w.npos; });
  };
  EXPECT_TRUE(has("Y: no control's RMS force")) << j["reference_warnings"].dump();
  EXPECT_FALSE(has("X: no control's RMS force"));
  // Fractions are left out where the reference is worse than none, never inverted.
  for (const char* axis : {"x", "y", "z"}) {
    const auto& f = j["fraction_of_reflex_reduction"][axis];
    const auto& red = j["reflex_reduction_rms_pct"][axis];
    if (red.get<double>() <= 0.1) {
      EXPECT_TRUE(f.is_null()) << axis;
    }
  }
}

}  // namespace
}  // namespace robian

namespace robian {
namespace {

// The torso behind a 2 ms command delay (a link: the board's tick then waits a whole period),
// learnt through a loop model that knows it or not.
ExperimentConfig delayed(bool model_knows, bool trip) {
  ExperimentConfig c = improved("improved.json");
  c.torso.command_delay_s = 0.002;
  c.model_delay_s = model_knows ? 0.002 : 0.0;
  if (!trip) c.controller.trip_window_s = c.controller.oscillation_s = 0.0;  // nor the oscillation watch
  return c;
}

// 30 s of learning, 20 s of steering.
ExperimentReport run_short(const ExperimentConfig& c, std::optional<Parameters> steer = {}) {
  ExperimentConfig short_run = c;  // (its fields may be set in code: not through the document)
  short_run.reseed(11);
  short_run.learn_s = 30.0;
  short_run.steer_s = 20.0;
  ExperimentOptions o;
  o.steer_network = std::move(steer);
  return run_experiment(short_run, o);
}

// Measured, seed 11, the full stages: a model blind to the delay ended at -2199 % on X (54 N RMS)
// with the guard's ten-second windows all within its limit (its estimate of no control is the
// model's, which the network's own force inflates); the trip's windows peaked at 700-2000 there,
// and at 0.75-6.7 on the healthy seeds 11-20. A model that knows the delay: X 14.3 Y 26.5 Z 15.9 %
// (with 30 s of learning instead of 120, it ends worse than none on two axes, untripped: the trip is
// for instability, the guard's windows for a network that is merely bad).
TEST(Trip, HoldsAnUnstableLearnerWithinOneGuardWindowAndLeavesAHealthyOneAlone) {
#ifdef ROBIAN_SANITIZED
  GTEST_SKIP() << "numbers, the Release tree checks them: deterministic, and ten times slower here";
#endif
  const ExperimentReport blind = run_short(delayed(false, true));
  EXPECT_EQ(blind.primary.trips, 1u);
  EXPECT_GT(blind.primary.trip_max_ratio, 100.0);
  EXPECT_TRUE(blind.primary.guard_held_at_end);
  // Held within the first guard window of the learning stage (10 s of 30): at least 2/3 of the
  // learning stage's steps held.
  EXPECT_GE(blind.primary.guard_held_steps, 2000u);
  for (int axis = 0; axis < 3; ++axis)  // steering held: the no-control level
    EXPECT_NEAR(blind.primary.steering.rms[axis], blind.none.rms[axis], 0.02 * blind.none.rms[axis] + 0.01);
  const ExperimentReport known = run(delayed(true, true), 11);  // the full stages
  EXPECT_EQ(known.primary.trips, 0u);
  EXPECT_EQ(known.primary.steering_trips, 0u);
  EXPECT_LT(known.primary.trip_max_ratio, 10.0);  // under the trip (measured 1.2-6.7 on healthy runs)
  const auto learned = reductions(known);
  for (int axis = 0; axis < 3; ++axis) EXPECT_GT(learned[axis], 5.0) << "axis " << axis;
}

// The trip's RMS floor is a setting (learning.guard.trip_floor_N): above every window's force, it
// leaves the blind learner above untripped, which the default 0.5 N trips.
TEST(Trip, ItsFloorIsASetting) {
#ifdef ROBIAN_SANITIZED
  GTEST_SKIP() << "numbers, the Release tree checks them: deterministic, and ten times slower here";
#endif
  ExperimentConfig c = delayed(false, true);
  c.controller.oscillation_s = 0.0;  // its trips are counted with the trip's
  c.reseed(11);
  c.learn_s = 12.0;
  c.steer_s = 5.0;
  ExperimentOptions o;
  o.references = false;
  const ExperimentReport tripped = run_experiment(c, o);
  EXPECT_EQ(tripped.primary.trips, 1u);
  c.controller.trip_floor_N = 1e5;
  const ExperimentReport untripped = run_experiment(c, o);
  EXPECT_EQ(untripped.primary.trips, 0u);
  EXPECT_LT(untripped.primary.trip_max_ratio, c.controller.trip_above);
}

// The frozen network of an unguarded run diverged; steering it with the trip on holds the masses.
// (Unguarded: neither the trip, the oscillation watch nor the fallback guard, which holds this run at
// neutral once a revert has not helped; the watch alone holds it too.)
TEST(Trip, WatchesTheFrozenNetworkWhileItSteers) {
#ifdef ROBIAN_SANITIZED
  GTEST_SKIP() << "numbers, the Release tree checks them: deterministic, and ten times slower here";
#endif
  ExperimentConfig bare = delayed(false, false);
  bare.controller.guard_window_s = 0.0;
  const ExperimentReport unguarded = run_short(bare);
  ASSERT_EQ(unguarded.primary.trips, 0u);
  ASSERT_GT(unguarded.primary.steering.rms[0], 5.0 * unguarded.none.rms[0]);  // it diverged
  const ExperimentReport watched = run_short(delayed(false, true), unguarded.primary.network);
  EXPECT_EQ(watched.primary.steering_trips, 1u);
  // Held after its first 1 s window of the 20 s: the RMS of the whole run sqrt(1/20) of the
  // diverged one and a little (measured: 0.21), not all of it.
  for (int axis = 0; axis < 3; ++axis)
    EXPECT_LT(watched.primary.steering.rms[axis], 0.35 * unguarded.primary.steering.rms[axis]) << axis;
  EXPECT_TRUE(std::any_of(watched.primary.warnings.begin(), watched.primary.warnings.end(),
                          [](const std::string& w) { return w.find("trip") != std::string::npos; }));
}

// Measured, seed 11: the delay found 1 ms (equivalent behind an interpolating board: both miss its
// tick), its fit 2.5 um RMS against 428 um with none; learned X 14.6 Y 25.2 Z 15.1 %.
TEST(Identification, ALearnerBlindToTheDelayIdentifiesItWhileStandingAndLearns) {
#ifdef ROBIAN_SANITIZED
  GTEST_SKIP() << "numbers, the Release tree checks them: deterministic, and ten times slower here";
#endif
  ExperimentConfig c = delayed(false, true);
  c.identify_delay = true;
  const ExperimentReport r = run(c, 11);
  ASSERT_TRUE(r.primary.identified.has_value());
  EXPECT_GE(r.primary.identified->steps, 1);
  EXPECT_LE(r.primary.identified->steps, 10);
  EXPECT_GT(r.primary.identified->zero_delay_rms_m, 10.0 * r.primary.identified->fit_rms_m);
  EXPECT_EQ(r.primary.trips, 0u);
  const auto learned = reductions(r);
  for (int axis = 0; axis < 3; ++axis) EXPECT_GT(learned[axis], 8.0) << "axis " << axis;
  c.stand_s = 1.5;
  EXPECT_THROW(run(c, 11), std::invalid_argument);  // too short a stand to identify in
}

TEST(TripFile, BadTripAndDelaySettingsAreRefusedNamingTheField) {
  const nlohmann::json base = [] {
    std::ifstream in(std::string(ROBIAN_RESOURCES) + "/experiments/improved.json");
    return nlohmann::json::parse(in);
  }();
  auto message = [&](const std::function<void(nlohmann::json&)>& change) {
    nlohmann::json j = base;
    change(j);
    try {
      parse_experiment(j, std::filesystem::path(std::string(ROBIAN_RESOURCES) + "/experiments/x.json"));
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  auto guard = [](nlohmann::json& j) -> nlohmann::json& { return j["learning"]["guard"]; };
  EXPECT_NE(message([&](auto& j) { guard(j)["trip_window_s"] = 0.001; }).find("learning.guard.trip_window_s"),
            std::string::npos);
  EXPECT_NE(message([&](auto& j) { guard(j)["trip_window_s"] = -1; }).find("learning.guard.trip_window_s"),
            std::string::npos);
  EXPECT_NE(message([&](auto& j) { guard(j)["trip_above"] = 0; }).find("learning.guard.trip_above"),
            std::string::npos);
  EXPECT_NE(message([&](auto& j) { guard(j)["trip_above"] = "high"; }).find("learning.guard.trip_above"),
            std::string::npos);
  EXPECT_NE(message([&](auto& j) {
              j["error"]["model"] = {{"delay_s", 0.0015}};
            }).find("error.model.delay_s"),
            std::string::npos);
  EXPECT_NE(message([&](auto& j) {
              j["error"]["model"] = {{"delay_s", 0.5}};
            }).find("error.model.delay_s"),
            std::string::npos);
  EXPECT_EQ(message([&](auto& j) { j["error"]["model"] = {{"delay_s", 0.002}}; }), "(accepted)");
  EXPECT_EQ(message([&](auto& j) { guard(j) = {{"trip_window_s", 1.0}}; }), "(accepted)");  // a trip alone
  for (const nlohmann::json& bad : {nlohmann::json(0.2), nlohmann::json(-1), nlohmann::json("long")})
    EXPECT_NE(message([&](auto& j) { guard(j)["oscillation_s"] = bad; }).find("learning.guard.oscillation_s"),
              std::string::npos)
        << bad;
  for (const nlohmann::json& bad : {nlohmann::json(0), nlohmann::json(-1), nlohmann::json(nullptr)})
    EXPECT_NE(message([&](auto& j) { guard(j)["oscillation_N"] = bad; }).find("learning.guard.oscillation_N"),
              std::string::npos)
        << bad;
  EXPECT_EQ(message([&](auto& j) {
              guard(j) = {{"oscillation_s", 2.0}, {"oscillation_N", 1.5}};
            }),
            "(accepted)");  // the watch alone
  for (const nlohmann::json& bad : {nlohmann::json(-1), nlohmann::json(0.001), nlohmann::json("soon")})
    EXPECT_NE(message([&](auto& j) { guard(j)["retry_s"] = bad; }).find("learning.guard.retry_s"),
              std::string::npos)
        << bad;
  EXPECT_NE(message([&](auto& j) {
              guard(j)["retry_s"] = 20.0;
              j["learning"]["replay"]["enabled"] = false;  // a retry's set is what replay learnt while held
            }).find("learning.guard.retry_s"),
            std::string::npos);
  EXPECT_EQ(message([&](auto& j) { guard(j)["retry_s"] = 20.0; }), "(accepted)");
  for (const nlohmann::json& bad : {nlohmann::json(1), nlohmann::json("yes"), nlohmann::json(nullptr)})
    EXPECT_NE(message([&](auto& j) { guard(j)["fall_trip"] = bad; }).find("learning.guard.fall_trip"),
              std::string::npos)
        << bad;
  EXPECT_EQ(message([&](auto& j) {
              guard(j) = {{"fall_trip", true}};
            }),
            "(accepted)");  // the fall trip alone
  EXPECT_NE(message([&](auto& j) {
              j["error"]["model"] = {{"identify_delay", "yes"}};
            }).find("error.model.identify_delay"),
            std::string::npos);
  EXPECT_EQ(message([&](auto& j) { j["error"]["model"] = {{"identify_delay", true}}; }), "(accepted)");
  EXPECT_NE(message([&](auto& j) {
              j["error"]["model"] = {{"identify_loop", 1}};
            }).find("error.model.identify_loop"),
            std::string::npos);
  EXPECT_EQ(message([&](auto& j) { j["error"]["model"] = {{"identify_loop", true}}; }), "(accepted)");
  for (const char* key : {"identify_loop", "identify_delay"})  // identification excites the stand
    EXPECT_NE(message([&](auto& j) {
                j["error"]["model"] = {{key, true}};
                j["stages"]["stand_s"] = 1.5;
              }).find(std::string("error.model.") + key + ": needs a stand stage of at least 2 s"),
              std::string::npos)
        << key;
}

}  // namespace
}  // namespace robian
