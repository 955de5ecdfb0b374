// resources/experiments/biped.json's claims on seeds it was not tuned on (the settings are
// improved.json's, with the oscillation watch and the retry after a hold, which were tried on
// seeds 1-4 only), with margins from the measured figures (docs/plant.md, "What the biped
// shows"). Seeds 21 and 26 are two of the five of 21-26 that learn. On seed 26 the initial network
// rocks the robot from one foot to the other, which the push estimates count as pushes: the
// watch, which needs no estimate, finds it, and the learner retries after a hold (it fell in
// steering before). This test checks what seeds 21 and 26 do, and the balance figures every
// controller reports.
#include <gtest/gtest.h>

#include <algorithm>

#include "plant/pushes.h"
#include "runtime/references.h"
#include "tests/runtime/improved_experiment.h"

namespace robian {
namespace {

using testing_improved::improved;
using testing_improved::reductions;
using testing_improved::run;

TEST(BipedExperiment, SeedTwentyOneLearnsWithTheRockingIdentifiedAndNoneFalls) {
#ifdef ROBIAN_SANITIZED
  GTEST_SKIP() << "numbers, the Release tree checks them: deterministic, and ten times slower here";
#endif
  const ExperimentReport r = run(improved("biped.json"), 21);
  // The rocking found while it stood (measured 5.6 and 5.9 Hz, gains -0.76 and -0.74).
  ASSERT_TRUE(r.primary.identified.has_value());
  for (int a : {0, 2}) {
    EXPECT_GT(r.primary.identified->base_mode[a].frequency_hz, 4.0) << "axis " << a;
    EXPECT_LT(r.primary.identified->base_mode[a].gain, -0.3) << "axis " << a;
  }
  // Measured: X 38.4, Y 18.7, Z 42.2 %; the oracle 61.3 / 63.2 % on X / Z.
  const auto learned = reductions(r);
  EXPECT_GT(learned[0], 30.0);
  EXPECT_GT(learned[2], 33.0);
  EXPECT_GT(learned[1], 10.0);
  // The paper's pushes bring the uncontrolled robot to the edge of its feet, never over it.
  ASSERT_TRUE(r.none.balance.has_value());
  ASSERT_TRUE(r.primary.steering.balance.has_value());
  ASSERT_TRUE(r.oracle.balance.has_value());
  EXPECT_EQ(r.none.balance->falls, 0u);
  EXPECT_LT(r.none.balance->min_margin_m, 0.005);
  EXPECT_EQ(r.primary.steering.balance->falls, 0u);
  EXPECT_GT(r.primary.steering.balance->min_margin_m, 0.02);  // measured 53 mm: further from the edge
  EXPECT_EQ(r.oracle.balance->falls, 0u);
  ASSERT_TRUE(r.primary.learning_balance.has_value());
  EXPECT_EQ(r.primary.learning_balance->falls, 0u);
  // The reflex, designed on the bolted trunk, drives the robot onto its toes (measured: least
  // margin 0 mm, RMS force 7 times none's on X).
  EXPECT_GT(r.reflex.rms[0], 3.0 * r.none.rms[0]);
}

// Seed 26's initial network sets up a lateral rocking from the stand on (measured before the
// watch: 30 N RMS on Z, the guard's ratio under its limit, a fall in steering). The watch finds it
// at its first probe; with no set judged yet the guard holds; replay learns from the held robot's
// pushes, and after retry_s the learner tries its set. Measured (120 s of learning, 60 s of
// steering): 1 trip, 2 holds, 2 retries, then X 29.4, Z 42.5 %; no fall (3 trips, 3 holds, 3
// retries and X 24.4, Z 41.4 % before the weight came off along the sensor's vertical).
TEST(BipedExperiment, SeedTwentySixRockingOnItsOwnIsTrippedRetriedAndLearnsWithoutAFall) {
#ifdef ROBIAN_SANITIZED
  GTEST_SKIP() << "numbers, the Release tree checks them: deterministic, and ten times slower here";
#endif
  ExperimentConfig c = improved("biped.json");
  c.steer_s = 20.0;  // a third of the steering: the same frozen set
  ASSERT_GT(c.controller.oscillation_s, 0.0);
  ASSERT_GT(c.controller.retry_s, 0.0);
  const ExperimentReport r = run(c, 26);
  EXPECT_GE(r.primary.oscillation_trips, 1u);
  EXPECT_GE(r.primary.guard_retries, 1u);
  EXPECT_FALSE(r.primary.guard_held_at_end);
  ASSERT_TRUE(r.primary.learning_balance.has_value());
  ASSERT_TRUE(r.primary.steering.balance.has_value());
  EXPECT_EQ(r.primary.learning_balance->falls, 0u);
  EXPECT_EQ(r.primary.steering.balance->falls, 0u);
  EXPECT_EQ(r.primary.steering_oscillation_probes, 0u);  // the frozen set is calm
  const auto learned = reductions(r);
  EXPECT_GT(learned[0], 15.0);  // measured 27.9 (20 s of steering; 23.3 before)
  EXPECT_GT(learned[2], 28.0);  // measured 39.8 (38.8 before)
}

// --steer-only on the biped finds its loop model as the learning run found it (the same stand,
// identified again), so that it steers the same bits; and on pushes past the toppling limit
// (steer_pushes) each fall is told by its push.
TEST(BipedExperiment, SteerOnlyIdentifiesAgainAndSteersTheSameAndFallsAreToldByTheirPushes) {
#ifdef ROBIAN_SANITIZED
  GTEST_SKIP() << "ten times slower here; the Release tree runs it";
#endif
  ExperimentConfig c = improved("biped.json");
  c.reseed(21);
  c.learn_s = 10.0;
  c.steer_s = 10.0;
  const ExperimentReport full = run_experiment(c, {});
  ExperimentOptions steer;
  steer.steer_network = full.primary.network;
  ExperimentOptions alone = steer;
  alone.references = false;
  const ExperimentReport again = run_experiment(c, alone);
  ASSERT_TRUE(again.primary.identified.has_value());
  EXPECT_EQ(again.primary.identified->base_mode[0].frequency_hz,
            full.primary.identified->base_mode[0].frequency_hz);
  EXPECT_EQ(again.primary.steering.rms, full.primary.steering.rms);

  ExperimentConfig past = c;
  past.steer_pushes = load_push_schedule(std::string(ROBIAN_RESOURCES) + "/pushes/biped-toppling.json");
  past.steer_s = 15.0;  // seed 22's schedule: none falls at its second push, at 10.9 s (measured)
  const ExperimentReport r = run_experiment(past, steer);
  const std::vector<Push> pushes = PushSchedule(steering_schedule(past)).pushes();
  for (const ForceFigures* f : {&r.none, &r.primary.steering}) {
    ASSERT_TRUE(f->balance.has_value());
    const BalanceFigures& b = *f->balance;
    ASSERT_EQ(b.fall_times_s.size(), b.falls);
    ASSERT_EQ(b.fall_pushes.size(), b.falls);
    for (std::size_t i = 0; i < b.falls; ++i) {
      const int p = b.fall_pushes[i];
      ASSERT_GE(p, 0);
      ASSERT_LT(p, static_cast<int>(pushes.size()));
      EXPECT_GE(b.fall_times_s[i], pushes[p].start_s);  // (a fresh robot: the stage's clock is the plant's)
      if (p + 1 < static_cast<int>(pushes.size())) {
        EXPECT_LT(b.fall_times_s[i], pushes[p + 1].start_s);
      }
    }
  }
  EXPECT_GE(r.none.balance->falls, 1u);
  // The fall trip (biped.json): the network falls where none does (measured: once, at none's
  // fall), which holds it for the rest, with the run's warning; report.json has the count.
  EXPECT_EQ(r.primary.steering.balance->falls, 1u);
  EXPECT_EQ(r.primary.steering.balance->fall_pushes, r.none.balance->fall_pushes);
  EXPECT_EQ(r.primary.steering_fall_trips, 1u);
  EXPECT_GE(r.primary.steering_trips, 1u);
  EXPECT_TRUE(std::any_of(r.primary.warnings.begin(), r.primary.warnings.end(),
                          [](const std::string& w) { return w.find("fall trip") != std::string::npos; }));
  const nlohmann::json guard = r.to_json()["modes"]["closed_loop"]["learning"]["guard"];
  EXPECT_EQ(guard["steering_fall_trips"].get<std::uint64_t>(), 1u);
  EXPECT_EQ(guard["fall_trips"].get<std::uint64_t>(), r.primary.fall_trips);
}
}  // namespace
}  // namespace robian
