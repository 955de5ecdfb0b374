// What the learning tab and learning.csv show, checked against what the controller did: one
// record per learning iteration, with the step it took; the network's inputs and errors in the
// trace as eq. 4 and 5 define them; the references' traces on the learned controller's clock.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <string>

#include <unistd.h>

#include "plant/pushes.h"
#include "runtime/experiment.h"
#include "runtime/references.h"
#include "runtime/trace.h"

namespace robian {
namespace {

ExperimentConfig paper_experiment() {
  ExperimentConfig c;
  c.source = "learning record";
  c.torso.sensor.force_noise_N = 0.05;
  c.pushes.start_s = 0.5;
  c.pushes.phases = {PushPhase{Axis::kX, 3, {6, 20}, {0.1, 0.4}, {0.3, 0.6}, 0.5},
                     PushPhase{Axis::kZ, 3, {6, 20}, {0.1, 0.4}, {0.3, 0.6}, 0.5}};
  c.stand_s = 0.3;
  c.learn_s = 4.0;
  c.steer_s = 2.0;
  c.steer_quiet_s = 0.3;
  c.controller.learner.eta = 0.01;
  c.controller.max_window = 40;
  c.controller.error_gain = {1.0, 0.5, 2.0};
  return c;
}

class LearningRecord : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One per process: ctest runs each test of the suite as a process of its own, side by side.
    dir_ = std::filesystem::temp_directory_path() /
           ("robian_learning_record_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    ExperimentOptions o;
    o.trace_csv = dir_ / "trace.csv";
    o.learning_csv = dir_ / "learning.csv";
    o.reference_traces = dir_;
    o.on_learn = [](const LearnSample&, double t) { live_.push_back(t); };
    report_ = new ExperimentReport(run_experiment(paper_experiment(), o));
  }
  static void TearDownTestSuite() {
    delete report_;
    std::filesystem::remove_all(dir_);
  }
  static std::filesystem::path dir_;
  static ExperimentReport* report_;
  static std::vector<double> live_;
};
std::filesystem::path LearningRecord::dir_;
ExperimentReport* LearningRecord::report_ = nullptr;
std::vector<double> LearningRecord::live_;

TEST_F(LearningRecord, OneRowPerIterationWithTheStepItTook) {
  const ExperimentConfig c = paper_experiment();
  const std::vector<LearnSample> rows = read_learning(dir_ / "learning.csv");
  ASSERT_EQ(rows.size(), report_->primary.iterations);
  ASSERT_EQ(live_.size(), rows.size());  // the live view saw every record too
  std::uint64_t applied = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const LearnSample& r = rows[i];
    EXPECT_EQ(r.iteration, i + 1);
    EXPECT_NEAR(r.time, live_[i], 1e-4);
    // Every 0.1 s in the learning stage.
    EXPECT_GE(r.time, c.stand_s - 1e-9);
    EXPECT_LE(r.time, c.stand_s + c.learn_s + 1e-9);
    if (i > 0) {
      EXPECT_NEAR(r.time - rows[i - 1].time, 0.1, 1e-6) << i;
    }
    EXPECT_TRUE(r.flags & LearnSample::kLearning);
    EXPECT_EQ(r.eta, c.controller.learner.eta);  // no decay asked
    if (r.outcome == static_cast<std::uint32_t>(LearnOutcome::kApplied)) {
      ++applied;
      EXPECT_GT(r.grad_norm, 0.0) << i;
      EXPECT_NE(r.loss, 0.0) << i;  // eq. 9: the sum of e_j y_j dt, of either sign
      // The gradient rule's step (eq. 10), no clipping, no guard: |delta theta| = eta |g|, unless
      // a time constant met its floor T_j >= dt.
      EXPECT_NEAR(r.step_norm, r.eta * r.grad_norm, 1e-6 * r.eta * r.grad_norm) << i;
      EXPECT_GE(r.tau_min, c.controller.spec.dt);
    } else {
      EXPECT_EQ(r.step_norm, 0.0) << i;  // nothing changed
    }
    EXPECT_LE(r.tau_min, r.tau_mean);
    EXPECT_LE(r.tau_mean, r.tau_max);
    EXPECT_GT(r.w_hidden, 0.0);
  }
  EXPECT_EQ(applied, report_->primary.applied);
  EXPECT_GT(applied, 0u);
  // The version after the last iteration is the frozen network's, as many updates on.
  EXPECT_EQ(rows.back().version, report_->primary.applied);
}

TEST_F(LearningRecord, TheTraceHasTheNetworksInputsAndItsInjectedErrors) {
  const ExperimentConfig c = paper_experiment();
  const Trace t = read_trace(dir_ / "trace.csv");
  ASSERT_TRUE(t.inputs);
  int checked = 0;
  for (std::size_t i = 1; i < t.rows.size(); ++i) {
    const StepSample& s = t.rows[i].sample;
    for (int a = 0; a < 3; ++a) {
      // eq. 5's force inputs: the period's mean force over the scale (the measured inputs).
      EXPECT_NEAR(s.input[a], s.force[a] / c.controller.force_scale_N, 1e-5 * (1 + std::abs(s.input[a])));
      // eq. 4, the paper's mode: the state stored at this step (the step before's) has the error
      // gain_j F_j of this period, the first consequence of its output.
      EXPECT_NEAR(s.error[a], c.controller.error_gain[a] * s.force[a], 1e-5 * (1 + std::abs(s.error[a])));
    }
    checked += s.force[0] != 0.0;
  }
  EXPECT_GT(checked, 100);
}

TEST_F(LearningRecord, TheReferencesTracesRunOnTheSteeringStagesClock) {
  const ExperimentConfig c = paper_experiment();
  const Trace learned = read_trace(dir_ / "trace.csv");
  std::vector<double> steering;
  for (const TraceRow& r : learned.rows)
    if (r.stage == 2) steering.push_back(r.sample.time);
  for (const char* name : {"none", "reflex", "oracle"}) {
    const Trace ref = read_trace(reference_trace_path(dir_, name));
    ASSERT_EQ(ref.rows.size(), steering.size()) << name;
    for (std::size_t i = 0; i < steering.size(); ++i) {
      EXPECT_NEAR(ref.rows[i].sample.time, steering[i], 1e-6) << name << " " << i;
      EXPECT_EQ(ref.rows[i].stage, 2);
    }
    // The same pushes at the same times as the learned controller's steering.
    for (std::size_t i = 0; i < steering.size(); ++i)
      EXPECT_EQ(ref.rows[i].sample.external,
                learned.rows[learned.rows.size() - steering.size() + i].sample.external)
          << name << " " << i;
    double sum_sq = 0;
    for (const TraceRow& r : ref.rows) {
      sum_sq += r.sample.force[0] * r.sample.force[0];
      if (std::string(name) == "none") {
        EXPECT_EQ(r.sample.target, (std::array<double, 3>{})) << "none moves nothing";
      }
    }
    EXPECT_GT(sum_sq, 0.0) << name;
  }
  EXPECT_NEAR(steering.front(), c.stand_s + c.learn_s, 1e-9);
}

// On the biped, whose sensor turns with the robot, a reference's trace has the trunk's weight
// taken off along the sensor's vertical (force_less_weight), as the learned controller's P does:
// each row is the period's mean of it, recomputed here from the measurements the reference saw.
// The pushes past the toppling limit tilt the robot enough that F_Y - W alone is off by newtons.
TEST(ReferenceTrace, OnATiltingRobotTheWeightComesOffAlongTheSensorsVertical) {
  ExperimentConfig c = load_experiment(ROBIAN_RESOURCES "/experiments/biped.json");
  c.steer_pushes = load_push_schedule(std::string(ROBIAN_RESOURCES) + "/pushes/biped-toppling.json");
  c.steer_s = 20.0;
  const TorsoConfig torso = experiment_torso(c);
  const double weight = torso.total_mass() * torso.gravity;
  const long per = c.schedule.sensor_per_propagation;
  std::vector<std::array<double, 3>> expected, upright;  // per row: along up, and F_Y - W alone
  std::array<double, 3> sum{}, sum_upright{};
  long k = 0, count = 0;
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("robian_reference_trace_test_" + std::to_string(::getpid()) + ".csv");
  (void)run_on_steering(
      c, torso,
      [&](const Measurement& m) {
        const std::array<double, 3> f = force_less_weight(m, weight);
        for (int a = 0; a < 3; ++a) {
          sum[a] += f[a];
          sum_upright[a] += m.wrench.force[a] - (a == 1 ? weight : 0.0);
        }
        ++count;
        if (k++ % per == 0) {
          std::array<double, 3> mean{}, mean_upright{};
          for (int a = 0; a < 3; ++a) mean[a] = sum[a] / count, mean_upright[a] = sum_upright[a] / count;
          expected.push_back(mean);
          upright.push_back(mean_upright);
          sum = sum_upright = {};
          count = 0;
        }
        return Command{};
      },
      path);
  const Trace trace = read_trace(path);
  std::filesystem::remove(path);
  ASSERT_EQ(trace.rows.size(), expected.size());
  double largest_tilt_share = 0.0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      const double traced = trace.rows[i].sample.force[a];
      EXPECT_NEAR(traced, expected[i][a], 1e-5 * std::max(1.0, std::abs(expected[i][a]))) << i << " " << a;
      largest_tilt_share = std::max(largest_tilt_share, std::abs(upright[i][a] - expected[i][a]));
    }
  }
  EXPECT_GT(largest_tilt_share, 1.0) << largest_tilt_share;  // N: what F_Y - W alone would leave
}

}  // namespace
}  // namespace robian
