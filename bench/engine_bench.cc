// Engine benchmarks: one propagation step (eq. 6-8) and one learning iteration (stages A-D)
// for n in {10, 14, 32, 64, 128, 256} and W_T in {10, 20, 50, 100}, next to a direct
// transcription of the paper's loops (engine/paper_loops.h).
//
// Networks have 6 inputs and 3 outputs like §6.1, the rest hidden (n = 14 is the 6-5-3 net).
// Run: build/bench/engine_bench --benchmark_filter=... ; docs/benchmarks.md has the figures.
#include <benchmark/benchmark.h>

#include <cmath>

#include "engine/history.h"
#include "engine/paper_loops.h"
#include "engine/tdbptt.h"

namespace robian {
namespace {

NetworkSpec spec_for(int n) {
  NetworkSpec spec;
  spec.topology = {6, n - 9, 3};
  return spec;
}

Eigen::VectorXd inputs_at(int t, int k) {
  Eigen::VectorXd u(k);
  for (int i = 0; i < k; ++i) u[i] = 0.5 * std::sin(0.05 * t + i);
  return u;
}

void BM_Propagate(benchmark::State& state) {
  const NetworkSpec spec = spec_for(static_cast<int>(state.range(0)));
  const Parameters p = initial_parameters(spec, InitRanges{}, 1);
  PropagationState s(spec);
  const Eigen::VectorXd u = inputs_at(0, spec.topology.inputs);
  for (auto _ : state) {
    propagate(spec, p, u, s);
    benchmark::DoNotOptimize(s.y.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Propagate)->ArgName("n")->Arg(10)->Arg(14)->Arg(32)->Arg(64)->Arg(128)->Arg(256);

void BM_PaperLoopsPropagate(benchmark::State& state) {
  const NetworkSpec spec = spec_for(static_cast<int>(state.range(0)));
  PaperLoopsCtrnn net(spec, initial_parameters(spec, InitRanges{}, 1), 10);
  const Eigen::VectorXd u = inputs_at(0, spec.topology.inputs);
  const Eigen::VectorXd e = Eigen::VectorXd::Constant(3, 0.1);
  for (auto _ : state) {
    net.step(u.data(), e.data());
    benchmark::DoNotOptimize(net.outputs().data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_PaperLoopsPropagate)->ArgName("n")->Arg(10)->Arg(14)->Arg(32)->Arg(64)->Arg(128)->Arg(256);

void window_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"n", "W"});
  for (int n : {10, 14, 32, 64, 128, 256})
    for (int w : {10, 20, 50, 100}) b->Args({n, w});
}

// A learner on a network of n neurons whose history already holds a full window of W steps.
struct WindowFixture {
  NetworkSpec spec;
  TdbpttLearner learner;
  History history;
  PropagationState state;
  Eigen::VectorXd errors = Eigen::VectorXd::Constant(3, 0.1);

  WindowFixture(int n, int w, double eta)
      : spec(spec_for(n)),
        learner(spec, initial_parameters(spec, InitRanges{}, 1), settings(w, eta), w),
        history(spec, w),
        state(spec) {
    for (int t = 0; t < w; ++t) {
      propagate(spec, learner.parameters(), inputs_at(t, spec.topology.inputs), state);
      history.push(state.y_prev, state.f, errors, learner.version());
    }
  }
  static LearnerSettings settings(int w, double eta) {
    LearnerSettings ls;
    ls.window = w;
    ls.eta = eta;
    return ls;
  }
};

// A learning iteration as the real-time learner runs it: photograph (A), costs (B),
// gradient (C), update (D). One stored step is pushed per iteration (a copy of ~2n doubles)
// so that the window always holds parameter versions the learner still keeps, as when it
// learns after every propagation step.
void BM_LearningIteration(benchmark::State& state) {
  // eta tiny: keep the network where it is; we time the arithmetic, not a trajectory.
  WindowFixture f(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), 1e-9);
  std::uint64_t applied = 0;
  for (auto _ : state) {
    f.history.push(f.state.y_prev, f.state.f, f.errors, f.learner.version());
    applied += f.learner.iterate(f.history).outcome == LearnOutcome::kApplied;
    benchmark::DoNotOptimize(f.learner.parameters().flat().data());
  }
  if (applied != static_cast<std::uint64_t>(state.iterations()))
    state.SkipWithError("an iteration was not applied");
}
BENCHMARK(BM_LearningIteration)->Apply(window_args);

// Stages B and C alone (no photograph, no update).
void BM_CostsAndGradient(benchmark::State& state) {
  WindowFixture f(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), 0.001);
  if (!f.learner.photograph(f.history)) state.SkipWithError("photograph failed");
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.learner.backpropagate_costs());
    f.learner.compute_gradient();
    benchmark::DoNotOptimize(f.learner.gradient().flat().data());
  }
}
BENCHMARK(BM_CostsAndGradient)->Apply(window_args);

void BM_PaperLoopsLearning(benchmark::State& state) {
  const NetworkSpec spec = spec_for(static_cast<int>(state.range(0)));
  const int w = static_cast<int>(state.range(1));
  PaperLoopsCtrnn net(spec, initial_parameters(spec, InitRanges{}, 1), w);
  const Eigen::VectorXd e = Eigen::VectorXd::Constant(3, 0.1);
  for (int t = 0; t < w; ++t) net.step(inputs_at(t, spec.topology.inputs).data(), e.data());
  for (auto _ : state) {
    net.learn(1e-9);
    benchmark::DoNotOptimize(net.gradient().flat().data());
  }
}
BENCHMARK(BM_PaperLoopsLearning)->Apply(window_args);

}  // namespace
}  // namespace robian

BENCHMARK_MAIN();
