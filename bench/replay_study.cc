// Replay offline (docs/experiment.md, "Replay"): the episodes of a learning schedule's push
// estimate, as the linear loop gives it (minus the period's mean push, optionally with noise),
// stored as the learning task stores them and replayed through the loop model with the replay
// steps of the experiment file. As the steps go on it prints, per axis, the imagined cost of the
// stored episodes and of the steering schedule's episodes against no control, and the RMS force
// reduction of the whole steering schedule run through the model in one piece: no episode, no
// cut, the cost that steering measures, in imagination.
// Usage: build/bench/replay_study [--config F] [--seed S] [--episode-s T] [--follow-s T] ...
#include <CLI/CLI.hpp>
#include <cstdio>
#include <random>

#include "engine/replay.h"
#include "runtime/experiment.h"

using namespace robian;

namespace {

// The push estimate of a schedule, per propagation period (network units: the period's mean
// push, negated, over the force scale), plus noise.
Eigen::MatrixXd estimate(PushScheduleConfig cfg, std::uint64_t seed, double length_s, double dt,
                         double scale_N, double noise, std::uint64_t noise_seed) {
  cfg.seed = seed;
  cfg.length_s = length_s;
  PushSchedule schedule(cfg);
  const int steps = static_cast<int>(length_s / dt);
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(3, steps);
  std::mt19937_64 rng(noise_seed);
  std::normal_distribution<double> gauss(0.0, noise);
  for (const Push& p : schedule.pushes()) {
    const int a = static_cast<int>(p.axis);
    for (int t = std::max(0, static_cast<int>(p.start_s / dt) - 1);
         t < std::min(steps, static_cast<int>(p.end_s() / dt) + 2); ++t)
      d(a, t) -= p.impulse_between(t * dt, (t + 1) * dt) / dt / scale_N;
  }
  if (noise > 0)
    for (int t = 0; t < steps; ++t)
      for (int a = 0; a < 3; ++a) d(a, t) += gauss(rng);
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Replay offline: stored episodes of a learning schedule replayed through the loop model"};
  std::string config_path = "resources/experiments/improved.json";
  std::uint64_t seed = 1;
  int steps = 3600, every = 600;
  double episode_s = -1, follow_s = -1, noise = 0.0, eta = -1;
  int batch = -1;
  app.add_option("--config", config_path, "experiment file (its replay settings, schedule and model)");
  app.add_option("--seed", seed, "the network's and the learning schedule's seed (steering: seed + 1)");
  app.add_option("--steps", steps, "replay steps (the file's 120 s of learning: 1200 x steps_per_period)");
  app.add_option("--every", every, "print every this many steps");
  app.add_option("--episode-s", episode_s, "learning.replay.episode_s instead of the file's");
  app.add_option("--follow-s", follow_s,
                 "learning.replay.follow_s instead of the file's (0: fixed episodes)");
  app.add_option("--noise", noise, "standard deviation of the estimate's noise (network units)");
  app.add_option("--eta", eta, "learning.replay.eta instead of the file's");
  app.add_option("--batch", batch, "learning.replay.batch instead of the file's");
  CLI11_PARSE(app, argc, argv);

  ExperimentConfig config = load_experiment(config_path);
  if (config.controller.spec.activation != Activation::kTanh) {
    std::fprintf(stderr, "replay_study: %s: needs a tanh network (no control is then the zero network)\n",
                 config_path.c_str());
    return 2;
  }
  if (config.steer_s < 6.0) {
    std::fprintf(stderr, "replay_study: %s: steer_s %g: needs at least 6 s of steering\n",
                 config_path.c_str(), config.steer_s);
    return 2;
  }
  config.seed = seed;
  ControllerConfig c = controller_config(config, ErrorMode::kClosedLoop);
  ReplaySettings rs = *c.replay;
  const double dt = c.spec.dt;
  if (episode_s > 0) rs.episode_steps = static_cast<int>(std::lround(episode_s / dt));
  if (eta > 0) rs.eta = eta;
  if (follow_s >= 0) rs.follow_steps = static_cast<int>(std::lround(follow_s / dt));
  if (batch > 0) rs.batch = batch;
  c.replay = rs;
  const LoopModel model = replay_model(c);
  const Parameters initial = initial_parameters(c.spec, config.init, seed);
  ReplayLearner replay(c.spec, model, rs, c.learner, initial);

  const double learn_s = config.stand_s + config.learn_s;
  const Eigen::MatrixXd learn =
      estimate(config.pushes, seed, learn_s, dt, c.force_scale_N, noise, seed * 7 + 1);
  for (int t = 0; t < learn.cols(); ++t) replay.store().observe({learn(0, t), learn(1, t), learn(2, t)});

  // The steering schedule through the model in one piece (at most 50 s), its last 5 s quiet, so
  // that its own end cuts no push.
  ReplaySettings long_settings = rs;
  const int steer_steps = std::min(5000, static_cast<int>(config.steer_s / dt));
  long_settings.episode_steps = steer_steps;
  long_settings.warmup_steps = 0;
  long_settings.follow_steps = 0;
  ReplayLearner judge(c.spec, model, long_settings, c.learner, initial);
  const Eigen::MatrixXd steer_d =
      estimate(config.pushes, seed + 1, config.steer_s + 1.0, dt, c.force_scale_N, noise, seed * 7 + 2);
  Eigen::MatrixXd steer = Eigen::MatrixXd::Zero(3, judge.store().length());
  steer.leftCols(std::min<Eigen::Index>(steer.cols(), steer_d.cols())) =
      steer_d.leftCols(std::min<Eigen::Index>(steer.cols(), steer_d.cols()));
  steer.rightCols(500 + model.lags).setZero();

  ReplayLearner test(c.spec, model, rs, c.learner, initial);
  for (int t = 0; t < steer_d.cols(); ++t)
    test.store().observe({steer_d(0, t), steer_d(1, t), steer_d(2, t)});
  auto test_cost = [&](const Parameters& p, int cls) {
    double cost = 0;
    for (int i = 0; i < test.store().count(cls, false); ++i)
      cost += test.episode_cost(p, test.store().episode(cls, false, i));
    return cost;
  };
  // No control: the zero network (tanh: every output 0).
  Parameters none = initial;
  none.weights().setZero();
  none.bias().setZero();
  auto store_cost = [&](const Parameters& p, int cls) {
    double cost = 0;
    for (int i = 0; i < replay.store().count(cls, false); ++i)
      cost += replay.episode_cost(p, replay.store().episode(cls, false, i));
    return cost;
  };
  auto axis_steer = [&](const Parameters& p, int axis) {
    Eigen::MatrixXd only = Eigen::MatrixXd::Zero(steer.rows(), steer.cols());
    only.row(axis) = steer.row(axis);
    return judge.episode_cost(p, only);
  };
  double none_store[3], none_steer[3], none_test[3];
  for (int k = 0; k < 3; ++k) {
    none_store[k] = store_cost(none, k);
    none_test[k] = test_cost(none, k);
  }
  for (int a = 0; a < 3; ++a) none_steer[a] = axis_steer(none, a);
  std::printf("episodes x %d y %d z %d quiet %d, length %d\n", replay.store().count(0, false),
              replay.store().count(1, false), replay.store().count(2, false), replay.store().count(3, false),
              replay.store().length());
  Parameters p = initial, next = initial;
  for (int s = 0; s <= steps; ++s) {
    if (s % every == 0) {
      std::printf(
          "step %5d stored X %.3f Y %.3f Z %.3f | steering in one piece: reduction X %5.1f Y %5.1f Z %5.1f "
          "%%\n",
          s, store_cost(p, 0) / none_store[0], store_cost(p, 1) / none_store[1],
          store_cost(p, 2) / none_store[2], 100 * (1 - std::sqrt(axis_steer(p, 0) / none_steer[0])),
          100 * (1 - std::sqrt(axis_steer(p, 1) / none_steer[1])),
          100 * (1 - std::sqrt(axis_steer(p, 2) / none_steer[2])));
      std::printf("           steering's episodes X %.3f Y %.3f Z %.3f\n", test_cost(p, 0) / none_test[0],
                  test_cost(p, 1) / none_test[1], test_cost(p, 2) / none_test[2]);
      std::fflush(stdout);
    }
    if (replay.step(p, next) == ReplayOutcome::kAccepted) p = next;
  }
  return 0;
}
