// Replay (engine/replay.h): the imagined episode's gradient against central finite differences
// of its cost, the stroke penalty, the acceptance test, the episode store's detector and its
// bad settings.
#include "engine/replay.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/engine/test_networks.h"

namespace robian {
namespace {

using testing::make_spec;
using testing::moderate_parameters;

// A loop shaped like the torso's: output j moves only axis j's force (a push and a pull-back)
// and its encoder input (3 + j), the force inputs are the pushes alone.
LoopModel axis_loop(int lags) {
  LoopModel m;
  m.lags = lags;
  m.response = Eigen::MatrixXd::Zero(6, 3 * lags);
  m.signal_response = Eigen::MatrixXd::Zero(3, 3 * lags);
  for (int j = 0; j < 3; ++j)
    for (int l = 0; l < lags; ++l) {
      const double x = 0.3 * l;
      m.signal_response(j, j * lags + l) = (1.0 + 0.3 * j) * std::exp(-x) * (1.0 - x);  // push, then pull
      m.response(3 + j, j * lags + l) = 0.5 * (l + 1) * std::exp(-0.5 * (l + 1));       // the mass follows
    }
  m.input_cost = Eigen::VectorXd::Zero(6);
  m.input_cost.tail(3).setConstant(0.05);
  m.signal_cost = Eigen::VectorXd::Ones(3);
  return m;
}

ReplaySettings small_settings() {
  ReplaySettings s;
  s.episode_steps = 30;
  s.warmup_steps = 5;
  s.release_steps = 3;
  s.quiet_every = 40;
  s.capacity = 4;
  s.holdout_capacity = 2;
  s.holdout_every = 3;
  s.batch = 3;
  s.onset_threshold = 0.3;
  s.acceptance = true;
  return s;
}

// A push on `axis` of height `a` from step `on` for `width` steps (a half sine), plus noise.
Eigen::MatrixXd push_episode(int length, int axis, double a, int on, int width, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  Eigen::MatrixXd e(3, length);
  for (int t = 0; t < length; ++t)
    for (int k = 0; k < 3; ++k) {
      e(k, t) = noise(rng);
      if (k == axis && t >= on && t < on + width) e(k, t) += a * std::sin(M_PI * (t - on + 0.5) / width);
    }
  return e;
}

double fd(ReplayLearner& r, const Parameters& p, const Eigen::MatrixXd& e, int index, double h) {
  Parameters plus = p, minus = p;
  plus.flat()[index] += h;
  minus.flat()[index] -= h;
  return (r.episode_cost(plus, e) - r.episode_cost(minus, e)) / (2 * h);
}

class ReplayGradient : public ::testing::TestWithParam<Activation> {};

TEST_P(ReplayGradient, MatchesCentralFiniteDifferencesOfTheImaginedEpisodeCost) {
  const NetworkSpec spec = make_spec(6, 4, 3, GetParam());
  const Parameters p = moderate_parameters(spec, 5);
  LoopModel model = axis_loop(8);
  model.input_limit = Eigen::VectorXd::Constant(6, std::numeric_limits<double>::infinity());
  model.input_limit.tail(3).setConstant(0.2);  // low, so that the penalty is active somewhere
  model.limit_cost = 10.0;
  const ReplaySettings s = small_settings();
  LearnerSettings ls;
  ReplayLearner replay(spec, model, s, ls, p);
  const Eigen::MatrixXd e = push_episode(replay.store().length(), 0, 1.5, 6, 12, 3);

  Parameters g(spec.size());
  const double cost = replay.add_episode_gradient(p, e, g);
  EXPECT_NEAR(cost, replay.episode_cost(p, e), 1e-12 * std::abs(cost));
  const int n = spec.size(), k = spec.topology.inputs;
  int checked = 0;
  double worst = 0.0;
  auto check = [&](int index) {
    const double numeric = fd(replay, p, e, index, 1e-6);
    // Relative, but not to entries far below the gradient's largest (rounding in the differences).
    const double scale = std::max(std::abs(numeric), 1e-3 * g.flat().cwiseAbs().maxCoeff());
    worst = std::max(worst, std::abs(g.flat()[index] - numeric) / scale);
    ++checked;
  };
  for (int j = k; j < n; ++j)
    for (int i = 0; i < n; ++i) check(j * n + i);    // weights into driven neuron j
  for (int j = k; j < n; ++j) check(n * n + j);      // biases
  for (int j = k; j < n; ++j) check(n * n + n + j);  // time constants
  EXPECT_GT(checked, 100);
  EXPECT_LT(worst, 2e-5) << "worst relative error over " << checked << " entries";
  // Weights into the inputs do not exist: no gradient.
  EXPECT_EQ(g.weights().leftCols(k).norm(), 0.0);
}

INSTANTIATE_TEST_SUITE_P(BothActivations, ReplayGradient,
                         ::testing::Values(Activation::kTanh, Activation::kLogistic));

TEST(Replay, StrokePenaltyKeepsTheImaginedMassOffItsStop) {
  // A long push whose unconstrained optimum follows it far beyond the stroke: with the penalty
  // the learnt network's imagined encoder stays near the limit; without, it goes far past it.
  const NetworkSpec spec = make_spec(6, 4, 3);
  const Parameters p0 = moderate_parameters(spec, 2);
  ReplaySettings s = small_settings();
  s.batch = 1;
  auto peak_position = [&](double limit_cost) {
    LoopModel model = axis_loop(8);
    model.input_cost.setZero();
    model.input_limit = Eigen::VectorXd::Constant(6, std::numeric_limits<double>::infinity());
    model.input_limit.tail(3).setConstant(0.3);
    model.limit_cost = limit_cost;
    ReplayLearner replay(spec, model, s, LearnerSettings{}, p0);
    const Eigen::MatrixXd e = push_episode(replay.store().length(), 0, 3.0, 5, 25, 1);
    Parameters p = p0, g(spec.size());
    for (int it = 0; it < 400; ++it) {  // plain descent on the one episode
      g.flat().setZero();
      replay.add_episode_gradient(p, e, g);
      g.weights().leftCols(6).setZero();
      p.flat() -= 0.02 * g.flat() / std::max(1.0, g.flat().norm());
      p.tau().tail(7) = p.tau().tail(7).cwiseMax(spec.dt);
    }
    Eigen::MatrixXd inputs;
    replay.imagine(p, e, inputs);
    return inputs.row(3).cwiseAbs().maxCoeff();  // the imagined X encoder, / stroke
  };
  const double with = peak_position(1000.0), without = peak_position(0.0);
  EXPECT_LT(with, 0.4) << "peak |encoder| with the penalty (limit 0.3)";
  EXPECT_GT(without, with + 0.2) << "peak |encoder| without it: the optimum needs the stroke";
}

// Feeds a store steps of a schedule: pushes on the axes at the given steps, noise between.
void feed(EpisodeStore& store, int steps, const std::vector<std::array<int, 2>>& pushes, double height,
          std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.02);
  for (int t = 0; t < steps; ++t) {
    std::array<double, 3> d{noise(rng), noise(rng), noise(rng)};
    for (const auto& [axis, on] : pushes)
      if (t >= on && t < on + 10) d[axis] += height * std::sin(M_PI * (t - on + 0.5) / 10);
    store.observe(d);
  }
}

TEST(EpisodeStore, FindsPushEpisodesPerAxisWithTheirWarmUpAndKeepsQuietOnes) {
  const ReplaySettings s = small_settings();
  EpisodeStore store(s, 8);
  ASSERT_EQ(store.length(), 38);
  // X at 100, Z at 200, Y at 300, X at 400; then quiet.
  feed(store, 700, {{0, 100}, {2, 200}, {1, 300}, {0, 400}}, 1.0, 4);
  EXPECT_EQ(store.stored(0), 2u);
  EXPECT_EQ(store.stored(1), 1u);
  EXPECT_EQ(store.stored(2), 1u);
  EXPECT_GE(store.stored(EpisodeStore::kQuiet), 3u);
  // The first X episode: the warm-up before the onset, the push inside the episode.
  const auto e = store.episode(0, false, 0);
  int onset = -1;
  for (int t = 0; t < store.length(); ++t)
    if (std::abs(e(0, t)) > s.onset_threshold) {
      onset = t;
      break;
    }
  EXPECT_EQ(onset, s.warmup_steps);
  // A quiet episode holds no push.
  const auto q = store.episode(EpisodeStore::kQuiet, false, 0);
  EXPECT_LT(q.cwiseAbs().maxCoeff(), s.onset_threshold);
  // Noise alone opens nothing.
  EpisodeStore noise_only(s, 8);
  feed(noise_only, 2000, {}, 0.0, 9);
  EXPECT_EQ(noise_only.stored(0) + noise_only.stored(1) + noise_only.stored(2), 0u);
}

TEST(EpisodeStore, HoldsOutEveryKthEpisodeAndOverwritesTheOldest) {
  const ReplaySettings s = small_settings();  // capacity 4, held out 2, every 3rd
  EpisodeStore store(s, 8);
  std::vector<std::array<int, 2>> pushes;
  for (int i = 0; i < 12; ++i) pushes.push_back({0, 60 + 80 * i});
  feed(store, 60 + 80 * 12 + 100, pushes, 1.0, 1);
  EXPECT_EQ(store.stored(0), 12u);
  EXPECT_EQ(store.count(0, true), 2);   // 4 held out, the newest 2 kept
  EXPECT_EQ(store.count(0, false), 4);  // 8 for training, the newest 4 kept
}

TEST(EpisodeStore, APushOnAnAxisWhoseEpisodeIsOpenJoinsIt) {
  const ReplaySettings s = small_settings();  // episodes of 38 steps
  EpisodeStore store(s, 8);
  feed(store, 300, {{0, 100}, {0, 125}, {0, 150}}, 1.0, 3);  // 25 steps apart
  EXPECT_EQ(store.stored(0), 2u);  // the first two in one episode, the third in the next
}

TEST(EpisodeStore, ARestartDropsTheOpenEpisode) {
  const ReplaySettings s = small_settings();
  EpisodeStore store(s, 8);
  feed(store, 110, {{0, 100}}, 1.0, 1);  // the push has begun
  store.restart();
  feed(store, 200, {}, 0.0, 2);
  EXPECT_EQ(store.stored(0), 0u);
}

// Whole episodes (follow_steps > 0): 10-step pushes, episodes of at most 60 credited steps that
// end once every axis has been quiet for 10.
ReplaySettings whole_settings() {
  ReplaySettings s = small_settings();
  s.episode_steps = 60;
  s.follow_steps = 10;
  s.acceptance = false;
  return s;
}

// The first column from which the episode is exactly zero (its end).
int end_of(const Eigen::Map<const Eigen::MatrixXd>& e) {
  int end = static_cast<int>(e.cols());
  while (end > 0 && e.col(end - 1).isZero(0.0)) --end;
  return end;
}

// feed()'s sine crosses the threshold one step after a push's start, so an episode opened by a
// push at step P begins at P + 1 - warmup (5): feed's step T is the episode's column T - P + 4.
TEST(EpisodeStore, AWholeEpisodeHoldsEveryPushOfItWithItsFollowThroughAndThenQuiet) {
  const ReplaySettings s = whole_settings();
  EpisodeStore store(s, 8);
  feed(store, 400, {{0, 100}, {0, 118}}, 1.0, 5);  // the second starts 8 steps after the first ends
  ASSERT_EQ(store.stored(0), 1u);                  // one episode: the second push joined it
  const auto e = store.episode(0, false, 0);
  EXPECT_GT(e(0, 104 - 96), 0.9);  // both pushes whole, at their peaks
  EXPECT_GT(e(0, 122 - 96), 0.9);
  // The second push is below half the threshold from step 128 (or 127: its last step, 0.156, is
  // within the noise of 0.15), released 3 steps later; the episode ends 10 quiet steps after
  // that, inside its 60 credited steps, and is zero after it: no noise, no push cut half-way.
  const int end = end_of(e);
  EXPECT_GE(end, 139 - 96);
  EXPECT_LE(end, 140 - 96);
  EXPECT_EQ(e.rightCols(store.length() - end).cwiseAbs().maxCoeff(), 0.0);
}

TEST(EpisodeStore, APushThatCannotEndInsideTheLongestEpisodeIsLeftOutOfIt) {
  const ReplaySettings s = whole_settings();
  EpisodeStore store(s, 8);
  // Never 10 quiet steps between these: the episode reaches its 60 steps during the fourth.
  feed(store, 500, {{0, 100}, {0, 115}, {0, 130}, {0, 145}}, 1.0, 6);
  ASSERT_EQ(store.stored(0), 1u);  // the fourth push, cut off, opens no episode of its own
  const auto e = store.episode(0, false, 0);
  for (int peak : {104, 119, 134}) EXPECT_GT(e(0, peak - 96), 0.9) << peak;  // three pushes whole
  // The episode is zero from the fourth's warm-up on (step 141), with the third's
  // follow-through (from step 141 to the end of the credited part, 15 steps) inside it.
  const int end = end_of(e);
  EXPECT_EQ(end, 141 - 96);
  EXPECT_EQ(e(0, 149 - 96), 0.0);
  EXPECT_EQ(e.rightCols(store.length() - end).cwiseAbs().maxCoeff(), 0.0);
}

TEST(EpisodeStore, AnEpisodeIsNotCutInsideAPushOfAnotherAxis) {
  const ReplaySettings s = whole_settings();
  EpisodeStore store(s, 8);
  // As above, but the push that cannot end is on Y, and it starts while X's third is under way
  // (X above half the threshold until 139): cutting at Y's warm-up (133) would cut X's third.
  // The episode ends before X's third instead (its warm-up, 126), the first two whole.
  feed(store, 500, {{0, 100}, {0, 115}, {0, 130}, {1, 137}}, 1.0, 7);
  ASSERT_EQ(store.stored(0), 1u);
  EXPECT_EQ(store.stored(1), 0u);  // Y's push joined X's episode and was left out of it
  const auto e = store.episode(0, false, 0);
  for (int peak : {104, 119}) EXPECT_GT(e(0, peak - 96), 0.9) << peak;
  EXPECT_EQ(end_of(e), 126 - 96);
}

TEST(EpisodeStore, NoEpisodeOpensWhileAPushLeftOutIsStillUnderWay) {
  const ReplaySettings s = whole_settings();
  EpisodeStore store(s, 8);
  // X held from 50 to 170: its episode cannot end inside 60 steps and is dropped. A Y push at
  // 150, while X is still on, opens no episode (X's tail would be in it); one at 260 does.
  for (int t = 0; t < 400; ++t) {
    std::array<double, 3> d{t >= 50 && t < 170 ? 1.0 : 0.0, 0.0, 0.0};
    for (int on : {150, 260})
      if (t >= on && t < on + 10) d[1] += std::sin(M_PI * (t - on + 0.5) / 10);
    store.observe(d);
  }
  EXPECT_EQ(store.stored(0), 0u);
  ASSERT_EQ(store.stored(1), 1u);
  EXPECT_EQ(store.episode(1, false, 0).row(0).cwiseAbs().maxCoeff(), 0.0);  // no X in it
}

TEST(EpisodeStore, AnEpisodeThatNeverQuietensIsDropped) {
  const ReplaySettings s = whole_settings();
  EpisodeStore store(s, 8);
  for (int t = 0; t < 300; ++t) store.observe({t >= 50 ? 1.0 : 0.0, 0.0, 0.0});  // a push that never ends
  EXPECT_EQ(store.stored(0), 0u);
}

// Pushes on the three axes in turn, both ways, with noise between.
void feed_pushes(EpisodeStore& store, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.02);
  for (int i = 0; i < count; ++i)
    for (int t = 0; t < 70; ++t) {
      std::array<double, 3> d{noise(rng), noise(rng), noise(rng)};
      if (t >= 20 && t < 32) d[i % 3] += (i % 2 ? 1.0 : -1.0) * (0.8 + 0.1 * (i % 5));
      store.observe(d);
    }
}

TEST(Replay, LearningOnPushesLowersTheHeldOutCost) {
  const NetworkSpec spec = make_spec(6, 4, 3);
  const Parameters p = moderate_parameters(spec, 4);
  ReplaySettings s = small_settings();
  s.eta = 0.01;
  ReplayLearner replay(spec, axis_loop(8), s, LearnerSettings{}, p);
  feed_pushes(replay.store(), 24, 2);
  Parameters q = p, out = p;
  for (int i = 0; i < 300; ++i) {
    const double held = replay.holdout_cost(q);
    if (replay.step(q, out) == ReplayOutcome::kAccepted) {
      EXPECT_LE(replay.holdout_cost(out), held) << "an accepted step never raises the held-out cost";
      q = out;
    }
  }
  EXPECT_GT(replay.accepted(), 50u);
  EXPECT_LT(replay.holdout_cost(q), 0.8 * replay.holdout_cost(p));
}

TEST(Replay, TheAcceptanceTestRejectsAStepThatRaisesTheHeldOutCost) {
  // From a network trained on the store, a step far too large (every parameter moved by 5)
  // raises the held-out cost: it is rejected, the output is left alone and the step shrinks.
  const NetworkSpec spec = make_spec(6, 4, 3);
  LearnerSettings ls;
  ls.tau_max = 0.5;  // so that the large step cannot silence the network by slowing it
  ReplaySettings s = small_settings();
  s.eta = 0.01;
  ReplayLearner trainer(spec, axis_loop(8), s, ls, moderate_parameters(spec, 4));
  feed_pushes(trainer.store(), 24, 2);
  Parameters q = moderate_parameters(spec, 4), out = q;
  for (int i = 0; i < 200; ++i)
    if (trainer.step(q, out) == ReplayOutcome::kAccepted) q = out;

  s.eta = 5.0;
  ReplayLearner replay(spec, axis_loop(8), s, ls, q);
  feed_pushes(replay.store(), 24, 2);  // the same store
  ASSERT_DOUBLE_EQ(replay.holdout_cost(q), trainer.holdout_cost(q));
  out = q;
  ASSERT_EQ(replay.step(q, out), ReplayOutcome::kRejected);
  EXPECT_EQ(out, q) << "a rejected step leaves the output alone";
  EXPECT_DOUBLE_EQ(replay.eta(), 5.0 * s.shrink);
  EXPECT_EQ(replay.rejected(), 1u);
  EXPECT_EQ(replay.accepted(), 0u);
}

TEST(ReplaySettings, BadValuesAreRefusedNamingTheField) {
  auto refused = [](auto change, const char* field) {
    ReplaySettings s;
    change(s);
    try {
      s.validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  refused([](ReplaySettings& s) { s.onset_threshold = 0; }, "onset_threshold");
  refused([](ReplaySettings& s) { s.onset_threshold = NAN; }, "onset_threshold");
  refused([](ReplaySettings& s) { s.warmup_steps = 200; }, "warmup_steps");
  refused([](ReplaySettings& s) { s.episode_steps = 0; }, "warmup_steps");
  refused([](ReplaySettings& s) { s.follow_steps = -1; }, "follow_steps");
  refused([](ReplaySettings& s) { s.follow_steps = s.episode_steps; }, "follow_steps");
  refused([](ReplaySettings& s) { s.follow_steps = s.episode_steps - s.warmup_steps; }, "follow_steps");
  refused([](ReplaySettings& s) { s.follow_steps = s.episode_steps - s.warmup_steps - s.release_steps; },
          "follow_steps");
  refused([](ReplaySettings& s) { s.capacity = 0; }, "capacity");
  refused([](ReplaySettings& s) { s.holdout_every = 1; }, "holdout_every");
  refused([](ReplaySettings& s) { s.batch = 0; }, "batch");
  refused([](ReplaySettings& s) { s.eta = -1; }, "eta");
  refused([](ReplaySettings& s) { s.eta_min = 1; }, "eta_min");
  refused([](ReplaySettings& s) { s.shrink = 1; }, "shrink");
  refused([](ReplaySettings& s) { s.grow = 0.5; }, "grow");
  refused([](ReplaySettings& s) { s.limit_cost = -1; }, "limit_cost");
  refused([](ReplaySettings& s) { s.deadline_fraction = 0; }, "deadline_fraction");
}

}  // namespace
}  // namespace robian
