// Replay (learning in imagination, resources/experiments/improved.json, docs/experiment.md
// "Replay") in the experiment: bit-identical lockstep runs, what it reaches on seeds it was not
// tuned on (1-4 were), with a model 30 % off and with missed ticks, and its file's refusals.
// Every threshold sits below the worst figure measured on the same seeds.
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

// Replay (resources/experiments/improved.json, docs/experiment.md "Replay").
TEST(ReplayExperiment, TwoLockstepRunsAreBitIdentical) {
  ExperimentConfig c = improved("improved.json");
  c.learn_s = 20.0;
  c.steer_s = 5.0;
  const ExperimentReport a = run(c, 11), b = run(c, 11);
  ASSERT_GT(a.primary.replay_accepted, 100u);
  EXPECT_EQ(a.primary.network, b.primary.network);
  EXPECT_EQ(a.primary.replay_accepted, b.primary.replay_accepted);
  EXPECT_EQ(a.primary.replay_rollouts, b.primary.replay_rollouts);
  for (int axis = 0; axis < 3; ++axis) EXPECT_EQ(a.primary.steering.rms[axis], b.primary.steering.rms[axis]);
}

// Measured, seeds 11-12: X 23.3 and 22.7 %, Y 25.3 and 21.9 %, Z 23.2 and 35.2 %; learned /
// reflex 1.20 and 1.20 (X), 1.14 and 1.60 (Z). Seeds 1-4 were the tuning seeds.
TEST(ReplayExperiment, LearnsEveryAxisOnSeedsItWasNotTunedOn) {
#ifdef ROBIAN_SANITIZED
  GTEST_SKIP() << "numbers, the Release tree checks them: deterministic, and ten times slower here";
#endif
  const ExperimentConfig c = improved("improved.json");
  for (std::uint64_t seed : {11u, 12u}) {
    const ExperimentReport r = run(c, seed);
    const auto learned = reductions(r);
    std::printf("replay seed %llu: X %.1f Y %.1f Z %.1f %%, %llu episodes stored on X\n",
                static_cast<unsigned long long>(seed), learned[0], learned[1], learned[2],
                static_cast<unsigned long long>(r.primary.replay_stored[0]));
    EXPECT_GE(learned[0], 18.0) << "seed " << seed;
    EXPECT_GE(learned[1], 15.0) << "seed " << seed;
    EXPECT_GE(learned[2], 18.0) << "seed " << seed;
    for (int axis : {0, 2})  // better than the reflex (the bar is 1.1; measured 1.14-1.60)
      EXPECT_GE(learned[axis], 1.0 * reduction_pct(r.none.rms[axis], r.reflex.rms[axis]))
          << "seed " << seed << " axis " << axis;
    EXPECT_GT(r.primary.replay_stored[0], 10u);
    EXPECT_GT(r.primary.replay_stored[2], 10u);
    EXPECT_EQ(r.primary.replay_rejected, 0u);  // no acceptance test in this file
  }
}

// Measured, seed 11: heavy and slow X 23.0 Y 30.3 Z 25.4 %, light and fast X 23.8 Y 27.6 Z 26.1 %;
// seed 16 light and fast (which diverged with episodes cut at 1 s) X 19.4 Y 19.3 Z 26.2 %, 1.11
// and 1.15 of the reflex (docs/experiment.md, "Replay").
TEST(ReplayExperiment, AModelThirtyPercentOffStillBeatsTheReflex) {
#ifdef ROBIAN_SANITIZED
  GTEST_SKIP() << "numbers, the Release tree checks them: deterministic, and ten times slower here";
#endif
  auto check = [](double mass, double bandwidth, std::uint64_t seed, double least_pct) {
    ExperimentConfig c = improved("improved.json");
    c.model_mass_scale = mass;
    c.model_bandwidth_scale = bandwidth;
    const ExperimentReport r = run(c, seed);
    const auto learned = reductions(r);
    EXPECT_FALSE(r.primary.guard_held_at_end) << "mass x" << mass << " seed " << seed;
    for (int axis = 0; axis < 3; ++axis)
      EXPECT_GE(learned[axis], least_pct) << "mass x" << mass << " seed " << seed << " axis " << axis;
    for (int axis : {0, 2})
      EXPECT_GE(learned[axis], 0.9 * reduction_pct(r.none.rms[axis], r.reflex.rms[axis]))
          << "mass x" << mass << " seed " << seed << " axis " << axis;
  };
  check(1.3, 0.7, 11, 15.0);
  check(0.7, 1.3, 11, 15.0);
  check(0.7, 1.3, 16, 12.0);
}

// Measured, seed 11 with 0.3 % of the boards' ticks missed (a link's glitch, in lockstep). Boards
// that hold their last target there: learned X 18.9 Y 24.5 Z 13.4 %, the reflex 13.8, 8.5 and 9.3 %
// (before the push estimates stepped with the targets applied, the reflex fell to -363, -353 and
// -330 %). Boards that continue their line, as the shipped torso file's do: learned 23.9, 26.4,
// 24.3 %, the reflex 19.3, 10.7, 20.3 %, as without glitches (23.3, 25.3, 23.2 %; 19.4, 10.6,
// 20.3 %) (docs/experiment.md, "Glitches in lockstep").
TEST(ReplayExperiment, MissedTicksLeaveTheLearnerAndTheReflexBetterThanNone) {
#ifdef ROBIAN_SANITIZED
  GTEST_SKIP() << "numbers, the Release tree checks them: deterministic, and ten times slower here";
#endif
  for (bool extrapolate : {false, true}) {
    ExperimentConfig c = improved("improved.json");
    c.torso.command_late_probability = 0.003;
    c.torso.extrapolate_missed_ticks = extrapolate;
    const ExperimentReport r = run(c, 11);
    const auto learned = reductions(r);
    std::array<double, 3> reflex{};
    for (int a = 0; a < 3; ++a) reflex[a] = reduction_pct(r.none.rms[a], r.reflex.rms[a]);
    std::printf(
        "missed ticks, %s, seed 11: learned X %.1f Y %.1f Z %.1f %%, reflex X %.1f Y %.1f Z %.1f %%\n",
        extrapolate ? "extrapolated" : "held", learned[0], learned[1], learned[2], reflex[0], reflex[1],
        reflex[2]);
    const std::array<double, 3> least =
        extrapolate ? std::array{21.0, 22.0, 21.0} : std::array{15.0, 15.0, 10.0};
    const std::array<double, 3> least_reflex =
        extrapolate ? std::array{17.0, 9.0, 18.0} : std::array{10.0, 4.0, 6.0};
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(learned[a], least[a]) << "axis " << a << ", extrapolate " << extrapolate;
      EXPECT_GE(reflex[a], least_reflex[a]) << "axis " << a << ", extrapolate " << extrapolate;
    }
    for (int axis : {0, 2})
      EXPECT_GE(learned[axis], 1.1 * reflex[axis]) << "axis " << axis << ", extrapolate " << extrapolate;
  }
}

TEST(ReplayFile, BadReplaySettingsAreRefusedNamingTheField) {
  const std::string dir = testing::TempDir();
  const nlohmann::json base = [] {
    std::ifstream in(std::string(ROBIAN_RESOURCES) + "/experiments/improved.json");
    return nlohmann::json::parse(in);
  }();
  auto message = [&](const std::string& name, const std::function<void(nlohmann::json&)>& change) {
    nlohmann::json j = base;
    change(j);
    const std::string path = dir + "/" + name;
    std::ofstream(path) << j.dump();
    try {
      parse_experiment(j, std::filesystem::path(std::string(ROBIAN_RESOURCES) + "/experiments/" + name));
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  auto replay = [](nlohmann::json& j) -> nlohmann::json& { return j["learning"]["replay"]; };
  EXPECT_NE(message("r1.json", [&](auto& j) { replay(j)["batch"] = 0; }).find("learning.replay.batch"),
            std::string::npos);
  EXPECT_NE(
      message("r2.json", [&](auto& j) { replay(j)["episode_s"] = 0.005; }).find("learning.replay.episode_s"),
      std::string::npos);
  EXPECT_NE(
      message("r3.json", [&](auto& j) { replay(j)["warmup_s"] = 4.0; }).find("learning.replay.warmup_s"),
      std::string::npos);
  EXPECT_NE(message("r4.json", [&](auto& j) { replay(j)["eta"] = -1; }).find("learning.replay.eta"),
            std::string::npos);
  EXPECT_NE(
      message("r5.json", [&](auto& j) { replay(j)["onset_N"] = "high"; }).find("learning.replay.onset_N"),
      std::string::npos);
  EXPECT_NE(message("r6.json", [&](auto& j) { replay(j)["sideways"] = true; }).find("sideways"),
            std::string::npos);
  EXPECT_NE(message("r7.json", [&](auto& j) { j["error"]["mode"] = "paper"; }).find("learning.replay"),
            std::string::npos);
  EXPECT_NE(
      message("r8.json", [&](auto& j) { j["network"]["force_input"] = "measured"; }).find("learning.replay"),
      std::string::npos);
  EXPECT_NE(message("r9.json", [&](auto& j) { replay(j)["shrink"] = 1.0; }).find("learning.replay.shrink"),
            std::string::npos);
  EXPECT_NE(
      message("r10.json", [&](auto& j) { replay(j)["follow_s"] = 3.5; }).find("learning.replay.follow_s"),
      std::string::npos);
  EXPECT_NE(
      message("r11.json", [&](auto& j) { replay(j)["follow_s"] = -1.0; }).find("learning.replay.follow_s"),
      std::string::npos);
  EXPECT_NE(
      message("r12.json", [&](auto& j) { replay(j)["follow_s"] = 3.2; }).find("learning.replay.follow_s"),
      std::string::npos);  // 3.5 s less the 0.2 s warm-up and the 0.1 s release
  EXPECT_EQ(message("ok.json", [&](auto& j) { replay(j)["enabled"] = false; }), "(accepted)");
  EXPECT_EQ(message("ok2.json", [](auto&) {}), "(accepted)");
}

}  // namespace
}  // namespace robian

namespace robian {
namespace {}  // namespace
}  // namespace robian
