// The real-time engine: the two schedulers, live settings, reproducibility and the loop models.
// (The lock-free publication under stress: lockfree_test.cc; the experiment file:
// experiment_file_test.cc.)
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "plant/ode_torso.h"
#include "runtime/balance_controller.h"
#include "runtime/experiment.h"
#include "runtime/force_stats.h"
#include "runtime/references.h"
#include "runtime/schedulers.h"
#include "telemetry/lockfree.h"

namespace robian {
namespace {

// ---- experiments ----

ExperimentConfig short_experiment() {
  ExperimentConfig c;
  c.source = "short";
  c.torso.sensor.force_noise_N = 0.05;
  c.pushes.start_s = 0.5;
  c.pushes.phases = {PushPhase{Axis::kX, 3, {6, 20}, {0.1, 0.4}, {0.3, 0.6}, 0.5},
                     PushPhase{Axis::kZ, 3, {6, 20}, {0.1, 0.4}, {0.3, 0.6}, 0.5}};
  c.stand_s = 0.3;
  c.learn_s = 3.0;
  c.steer_s = 2.0;
  c.steer_quiet_s = 0.3;
  c.controller.spec = NetworkSpec{Topology{6, 5, 3}, Activation::kTanh, 0.01};
  c.controller.learner.eta = 0.01;
  c.controller.max_window = 40;
  c.compare_mode = ErrorMode::kSensitivity;
  return c;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Experiment, LockstepRunsAreReproducibleBitForBit) {
  const auto dir = std::filesystem::temp_directory_path() / "robian_runtime_test";
  std::filesystem::create_directories(dir);
  const ExperimentConfig c = short_experiment();
  ExperimentOptions o;
  o.trace_csv = dir / "a.csv";
  const ExperimentReport a = run_experiment(c, o);
  o.trace_csv = dir / "b.csv";
  const ExperimentReport b = run_experiment(c, o);
  EXPECT_EQ(a.primary.network, b.primary.network);
  ASSERT_TRUE(a.compared && b.compared);
  EXPECT_EQ(a.compared->network, b.compared->network);
  EXPECT_EQ(a.primary.steering.rms, b.primary.steering.rms);
  EXPECT_EQ(a.oracle.rms, b.oracle.rms);
  const std::string trace = slurp(dir / "a.csv");
  EXPECT_EQ(trace, slurp(dir / "b.csv"));
  // One row per propagation step of the stand, learning and steering stages, plus the header.
  const auto rows = std::count(trace.begin(), trace.end(), '\n');
  EXPECT_EQ(rows, 1 + std::lround((c.stand_s + c.learn_s + c.steer_s) / 0.01));
  EXPECT_GT(a.primary.applied, 0u);
  EXPECT_EQ(a.primary.applied, a.primary.iterations - 0);  // every iteration had a full window
  // A different seed is a different experiment.
  ExperimentConfig other = c;
  other.reseed(7);
  o.trace_csv.clear();
  EXPECT_FALSE(run_experiment(other, o).primary.network == a.primary.network);
}

TEST(Experiment, SteerOnlyWithTheStoredNetworkReproducesTheSteeringStage) {
  const ExperimentConfig c = short_experiment();
  const ExperimentReport full = run_experiment(c, {});
  ExperimentOptions steer;
  steer.steer_network = full.primary.network;
  const ExperimentReport again = run_experiment(c, steer);
  EXPECT_TRUE(again.steer_only);
  EXPECT_EQ(again.primary.steering.rms, full.primary.steering.rms);
  EXPECT_EQ(again.primary.applied, 0u);
}

// A robot with feet: each fall of the stage kept with the push that began last before it, in the
// schedule's clock (push_origin behind the plant's); falls before the stage are not its own.
TEST(ForceStats, EachFallIsToldByThePushThatBeganLastBeforeIt) {
  const std::vector<Push> pushes{{1.0, 0.5, Axis::kX, 30.0, PushProfile::kSmooth},
                                 {3.0, 0.5, Axis::kZ, 40.0, PushProfile::kSmooth},
                                 {6.0, 1.0, Axis::kX, -50.0, PushProfile::kSmooth}};
  auto stage = [](const std::vector<Push>* schedule) {
    ForceAccumulator stats;
    stats.pushes = schedule;
    stats.push_origin = 0.5;
    Measurement m;
    m.stance.known = true;
    m.stance.falls = 2;  // before the stage
    m.stance.margin_m = 0.05;
    for (int k = 0; k <= 10000; ++k) {
      m.time = 0.25 + 1e-3 * k;
      for (double at : {0.8, 2.0, 3.2, 7.0})
        if (std::abs(m.time - at) < 1e-9) ++m.stance.falls;  // schedule 0.3, 1.5, 2.7, 6.5 s
      stats.add(m);
    }
    return stats.figures();
  };
  const ForceFigures f = stage(&pushes);
  ASSERT_TRUE(f.balance.has_value());
  EXPECT_EQ(f.balance->falls, 4u);
  EXPECT_NEAR(f.balance->first_fall_s, 0.55, 1e-9);
  ASSERT_EQ(f.balance->fall_times_s.size(), 4u);
  EXPECT_NEAR(f.balance->fall_times_s[3], 6.75, 1e-9);
  EXPECT_EQ(f.balance->fall_pushes, (std::vector<int>{-1, 0, 0, 2}));
  EXPECT_EQ(stage(nullptr).balance->fall_pushes, (std::vector<int>{-1, -1, -1, -1}));  // no schedule known
  // A plant reset within the stage counts its falls afresh, below the stage's first count: no fall.
  ForceAccumulator reset;
  Measurement m;
  m.stance.known = true;
  m.stance.falls = 3;
  reset.add(m);
  m.time = 1.0;
  m.stance.falls = 0;
  reset.add(m);
  EXPECT_EQ(reset.figures().balance->falls, 0u);
}

// The report's forces are the sensor's less the trunk's weight however the sensor is turned
// (force_less_weight): a trunk at rest on a tilted sensor has none, and an upright one F_Y - W.
TEST(ForceStats, TheWeightComesOffAlongTheSensorsVertical) {
  const double w = 127.5;
  ForceAccumulator tilted, upright;
  tilted.weight = upright.weight = w;
  Measurement m;
  m.up = {0.0, std::cos(0.2), std::sin(0.2)};
  for (int a = 0; a < 3; ++a) m.wrench.force[a] = w * m.up[a] + (a == 0 ? 3.0 : 0.0);
  tilted.add(m);
  Measurement n;
  n.wrench.force = {3.0, w + 4.0, -2.0};
  upright.add(n);
  const ForceFigures t = tilted.figures(), u = upright.figures();
  EXPECT_NEAR(t.rms[0], 3.0, 1e-12);
  EXPECT_NEAR(t.rms[1], 0.0, 1e-12);
  EXPECT_NEAR(t.rms[2], 0.0, 1e-12);                         // not W sin(0.2) = 25 N
  EXPECT_EQ(u.rms, (std::array<double, 3>{3.0, 4.0, 2.0}));  // F_Y less the weight, to the bit
}

TEST(Experiment, ReportHasTheFieldsScriptsRelyOn) {
  const ExperimentReport r = run_experiment(short_experiment(), {});
  const auto j = r.to_json();
  for (const char* key : {"reduction_rms_pct", "oracle_reduction_rms_pct", "steering", "baseline", "timing",
                          "deadline_misses", "rejected_steps", "seed", "settings", "learning_curve", "modes"})
    EXPECT_TRUE(j.contains(key)) << key;
  for (const char* axis : {"x", "y", "z"}) {
    EXPECT_TRUE(j["steering"]["rms_force_N"].contains(axis));
    EXPECT_TRUE(j["baseline"]["rms_force_N"].contains(axis));
  }
  for (const char* task : {"propagation", "photograph", "backprop_costs", "gradient", "update"})
    for (const char* stat : {"mean_us", "p99_us", "max_us"}) EXPECT_TRUE(j["timing"][task].contains(stat));
  EXPECT_TRUE(j["modes"].contains("paper"));
  EXPECT_TRUE(j["modes"].contains("sensitivity"));
  EXPECT_EQ(j["timing"]["propagation"]["count"].get<int>(), std::lround((0.3 + 3.0 + 2.0) / 0.01));
  EXPECT_TRUE(j["oracle"]["certified"].get<bool>());
}

// ---- live settings ----

struct Rig {
  ExperimentConfig c = short_experiment();
  OdeTorso plant{c.torso};
  PushSchedule pushes{[&] {
    PushScheduleConfig p = c.pushes;
    p.length_s = 20.0;
    return p;
  }()};
  ControllerConfig k = [&] {
    ControllerConfig config{c.controller};  // the file's settings, the defaults' loop model
    config.weight_N = c.torso.total_mass() * c.torso.gravity;
    return config;
  }();
  BalanceController controller{k, initial_parameters(k.spec, c.init, 3)};
};

TEST(LiveSettings, EtaAndWindowChangeWhileLockstepRunsAndOnlyFromThenOn) {
  Rig changed, steady;
  RunPlan plan;
  plan.seconds = 2.0;
  plan.observe_every_s = 0.05;
  std::vector<Parameters> before_change;
  plan.disturbance = pushes_of(&changed.pushes);
  plan.observer = [&](double t) {
    if (std::abs(t - 1.0) < 1e-9) {
      LearnerSettings s = changed.controller.learner_settings();
      s.eta = 0.05;
      s.window = 25;
      changed.controller.set_learner_settings(s);
    }
    return true;
  };
  std::vector<std::uint64_t> versions;
  run_lockstep(changed.plant, changed.controller, changed.c.schedule, plan);
  RunPlan plain = plan;
  plain.disturbance = pushes_of(&steady.pushes);
  plain.observer = nullptr;
  run_lockstep(steady.plant, steady.controller, steady.c.schedule, plain);

  EXPECT_EQ(changed.controller.effective_window(), 25);
  EXPECT_DOUBLE_EQ(changed.controller.effective_eta(), 0.05);
  EXPECT_EQ(steady.controller.effective_window(), 10);
  // Propagation never stopped: every step ran.
  EXPECT_EQ(changed.controller.counters().propagations.load(), 200u);
  EXPECT_FALSE(changed.controller.parameters() == steady.controller.parameters());

  // Before the change both runs are the same, bit for bit: compare their first second of
  // telemetry.
  RecordStream<StepSample>::Reader a(changed.controller.streams().samples),
      b(steady.controller.streams().samples);
  std::vector<StepSample> sa, sb;
  a.drain([&](const StepSample& s) { sa.push_back(s); });
  b.drain([&](const StepSample& s) { sb.push_back(s); });
  ASSERT_EQ(sa.size(), 200u);
  ASSERT_EQ(sb.size(), 200u);
  for (int i = 0; i <= 100; ++i) EXPECT_EQ(sa[i].output, sb[i].output) << "step " << i;
  int differ = 0;
  for (int i = 101; i < 200; ++i) differ += sa[i].output != sb[i].output;
  EXPECT_GT(differ, 50);
}

TEST(LiveSettings, InvalidChangesAreRefusedAndChangeNothing) {
  Rig rig;
  const LearnerSettings before = rig.controller.learner_settings();
  LearnerSettings bad = before;
  bad.eta = 0.0;
  EXPECT_THROW(rig.controller.set_learner_settings(bad), std::invalid_argument);
  bad = before;
  bad.window = 0;
  EXPECT_THROW(rig.controller.set_learner_settings(bad), std::invalid_argument);
  bad.window = rig.k.max_window + 1;
  EXPECT_THROW(rig.controller.set_learner_settings(bad), std::invalid_argument);
  EXPECT_EQ(rig.controller.learner_settings().window, before.window);
  EXPECT_EQ(rig.controller.learner_settings().eta, before.eta);
  Parameters wrong(3);
  EXPECT_THROW(rig.controller.replace_parameters(wrong), std::invalid_argument);
}

// A short real-time run: both threads, the live change taken without stopping propagation.
// Timing is not asserted (the machine is shared); the counts are.
TEST(RealtimeScheduler, RunsBothTasksAndTakesLiveChanges) {
  Rig rig;
  RunPlan plan;
  plan.seconds = 1.0;
  plan.disturbance = pushes_of(&rig.pushes);
  plan.observe_every_s = 0.02;
#if defined(__SANITIZE_THREAD__)
  plan.realtime_privileges = false;  // the sanitizer's shadow memory cannot be locked
#endif
  bool changed = false;
  plan.observer = [&](double t) {
    if (!changed && t > 0.4) {
      LearnerSettings s = rig.controller.learner_settings();
      s.window = 30;
      rig.controller.set_learner_settings(s);
      changed = true;
    }
    return true;
  };
  const RunResult r = run_realtime(rig.plant, rig.controller, rig.c.schedule, plan);
  EXPECT_NEAR(r.simulated_s, 1.0, 1e-9);
  EXPECT_EQ(rig.controller.counters().propagations.load(), 100u);
  EXPECT_GE(rig.controller.counters().learning_iterations.load(), 8u);
  EXPECT_EQ(rig.controller.effective_window(), 30);
  TimingSummary summary;
  RecordStream<TaskEvent>::Reader p(rig.controller.streams().propagation_events),
      l(rig.controller.streams().learning_events);
  p.drain([&](const TaskEvent& e) { summary.add(e); });
  l.drain([&](const TaskEvent& e) { summary.add(e); });
  EXPECT_EQ(summary.duration[static_cast<int>(Task::kPropagation)].count(), 100u);
  EXPECT_GE(summary.duration[static_cast<int>(Task::kGradient)].count(), 8u);
  for (const auto& w : r.warnings) std::printf("warning: %s\n", w.c_str());
}

TEST(Scheduler, RejectsBadPeriods) {
  Schedule s;
  s.sensor_per_propagation = 0;
  EXPECT_THROW(s.validate(), std::invalid_argument);
  s = Schedule{};
  s.propagation_per_learning = 0;
  EXPECT_THROW(s.validate(), std::invalid_argument);
}

// ---- configuration files ----

TEST(SensitivityMode, TheLoopModelMatchesTheSimulatedTorso) {
  TorsoConfig torso;
  torso.sensor.force_noise_N = 0.0;
  OdeTorso plant(torso);
  ControllerConfig k;
  k.model_torso = torso;
  const auto model = loop_sensitivity(k);
  std::array<double, 6> measured{};
  for (int period = 0; period < 6; ++period) {
    double sum = 0.0;
    for (int i = 0; i < 10; ++i) {
      Command c;
      c.target[0] = period == 0 ? 0.001 : 0.0;
      plant.advance(c);
      sum += plant.exact_wrench().force[0];
    }
    measured[period] = sum / 10.0;
  }
  for (int l = 0; l < 6; ++l) {
    std::printf("s_%d: model %+.4f, torso %+.4f\n", l, model[l], measured[l] / measured[0]);
    EXPECT_NEAR(measured[l] / measured[0], model[l], 0.02) << "period " << l;
  }
  EXPECT_GT(measured[0], 0.0);  // a target ahead pushes the sensor forward first
  EXPECT_LT(model[1], 0.0);     // then pulls it back
}

// The closed-loop mode's model against the simulated torso, every axis, the default scenario's
// interpolating boards: the network's output held at 0.01 for one period (inside the motors' limits), then 0;
// the period-mean force and the end-of-period encoder, in the network's units, for the next 40 periods.
TEST(ClosedLoopMode, TheLoopModelMatchesTheSimulatedTorso) {
  TorsoConfig torso = load_torso_config(std::string(ROBIAN_RESOURCES) + "/plant/robian-torso.json");
  torso.sensor.force_noise_N = 0.0;
  torso.sensor.encoder_resolution_m = 1e-9;
  ControllerConfig k;
  k.model_torso = torso;
  for (int a = 0; a < 3; ++a) k.stroke_m[a] = torso.actuator[a].stroke_m;
  const LoopModel model = closed_loop_model(k);
  ASSERT_GE(model.lags, 40);
  EXPECT_LE(model.lags, 200);
  for (int a = 0; a < 3; ++a) {
    OdeTorso plant(torso);
    const double weight = a == 1 ? torso.total_mass() * torso.gravity : 0.0;
    for (int i = 0; i < 200; ++i) plant.advance(Command{});  // settle the Y board under its load
    double rest = 0.0;
    for (int i = 0; i < 10; ++i) rest += plant.exact_wrench().force[a] / 10.0, plant.advance(Command{});
    double worst = 0.0, peak = 0.0;
    for (int period = 0; period < 40; ++period) {
      double sum = 0.0;
      for (int i = 0; i < 10; ++i) {
        Command c;
        c.target[a] = period == 0 ? 0.01 * torso.actuator[a].stroke_m : 0.0;
        plant.advance(c);
        sum += plant.exact_wrench().force[a];
      }
      const double force = (sum / 10.0 - rest) / k.force_scale_N;
      const double predicted = 0.01 * model.response(a, a * model.lags + period);
      worst = std::max(worst, std::abs(force - predicted));
      peak = std::max(peak, std::abs(predicted));
      const double encoder = plant.measure().encoder[a] / torso.actuator[a].stroke_m;
      EXPECT_NEAR(encoder, 0.01 * model.response(3 + a, a * model.lags + period), 2e-4) << "axis " << a;
    }
    std::printf("axis %d: worst force error %.2g of a %.2g peak (network units)\n", a, worst, peak);
    EXPECT_LT(worst, 1e-4 * peak) << "axis " << a;
    (void)weight;
  }
}

// The closed-loop mode with the push estimate as force inputs, its loop model the torso's own.
ControllerConfig closed_loop_on(const TorsoConfig& torso) {
  ControllerConfig k;
  k.error_mode = ErrorMode::kClosedLoop;
  k.force_input = ForceInput::kPushEstimate;
  k.weight_N = torso.total_mass() * torso.gravity;
  k.model_torso = torso;
  for (int a = 0; a < 3; ++a) k.stroke_m[a] = torso.actuator[a].stroke_m;
  return k;
}

// The controller's push estimate (the network's force inputs) steps its model with the targets the
// torso says its boards applied: a target that missed the board's tick is no push. A network whose
// outputs follow its force inputs alone stays at rest while the masses move and ticks are missed;
// told nothing of what was applied, the same network answers the missed ticks.
TEST(ClosedLoopMode, AMissedTickIsNoPushToTheNetwork) {
  TorsoConfig torso = load_torso_config(std::string(ROBIAN_RESOURCES) + "/plant/robian-torso.json");
  torso.sensor.force_noise_N = 0.0;
  torso.command_late_probability = 0.2;
  auto worst_output = [&](bool applied_known) {
    OdeTorso plant(torso);
    const ControllerConfig k = closed_loop_on(torso);
    Parameters p = initial_parameters(k.spec, InitRanges{}, 1);
    p.weights().setZero();
    p.bias().setZero();
    const int n = k.spec.size();
    for (int a = 0; a < 3; ++a) p.weights()(a, n - 3 + a) = 5.0;  // force input a -> output a
    BalanceController controller(k, p);
    controller.set_learning(false);
    controller.set_excitation(0.3, 1000000);  // the targets move the masses, whatever the outputs
    RecordStream<StepSample>::Reader samples(controller.streams().samples);
    double worst = 0.0;
    Command c;
    for (long i = 0; i < 10000; ++i) {
      Measurement m = plant.measure();
      m.applied_known = m.applied_known && applied_known;
      if (!applied_known) m.status &= ~kStatusTickMissed;  // told nothing of what the boards did
      controller.measure(m);
      if (i % 10 == 0) c = controller.propagate(m.time, {0.0, 0.0, 0.0});
      plant.advance(c);
      samples.drain([&](const StepSample& s) {
        for (double y : s.output) worst = std::max(worst, std::abs(y));
      });
    }
    EXPECT_GT(plant.late_commands(), 5u);  // the excitation's targets change every few periods
    return worst;
  };
  EXPECT_LT(worst_output(true), 1e-3);
  EXPECT_GT(worst_output(false), 0.05);
}

// A board that holds its masses (HOLD or stopped, kStatusBoardHeld) does not take the targets:
// while it says so, P holds its last command, counts the step and stores nothing, so that the
// learner learns nothing from targets that were never applied; after it, the controller goes on.
TEST(ClosedLoopMode, ABoardThatHoldsIsHeldThroughAndTaughtNothing) {
  TorsoConfig torso = load_torso_config(std::string(ROBIAN_RESOURCES) + "/plant/robian-torso.json");
  OdeTorso plant(torso);
  const ControllerConfig k = closed_loop_on(torso);
  BalanceController controller(k, initial_parameters(k.spec, InitRanges{}, 1));
  controller.set_excitation(0.3, 1000000);  // targets that change, whatever the network does
  RecordStream<StepSample>::Reader samples(controller.streams().samples);
  constexpr long kHeldFrom = 3000, kHeldTo = 3500;  // sensor periods: P steps 300-350 see them
  Command c, before_hold;
  int held_ps = 0, changed_while_held = 0;
  std::vector<std::uint64_t> sampled_steps;
  for (long i = 0; i < 5000; ++i) {
    Measurement m = plant.measure();
    const bool held = i >= kHeldFrom && i < kHeldTo;
    if (held) m.status |= kStatusBoardHeld;
    controller.measure(m);
    if (i % 10 == 0) {
      if (i == kHeldFrom) before_hold = c;
      c = controller.propagate(m.time, {0.0, 0.0, 0.0});
      if (held || i == kHeldTo) {  // (the P after the hold: its period had held measurements)
        ++held_ps;
        changed_while_held += c.target != before_hold.target;
      }
    }
    plant.advance(c);
    samples.drain([&](const StepSample& s) { sampled_steps.push_back(s.step); });
  }
  const auto& n = controller.counters();
  EXPECT_EQ(n.board_held_steps.load(), static_cast<std::uint64_t>(held_ps));
  EXPECT_EQ(n.link_lost_steps.load(), 0u);
  EXPECT_EQ(changed_while_held, 0);
  EXPECT_EQ(held_ps, 51);
  // No sample of a held step, and samples again after the hold.
  for (std::uint64_t s : sampled_steps) EXPECT_FALSE(s >= 300 && s <= 350) << "step " << s;
  EXPECT_GT(
      std::count_if(sampled_steps.begin(), sampled_steps.end(), [](std::uint64_t s) { return s > 350; }),
      100);
}

// A run that begins asks its plant to resume (a board that stopped on its own between two runs is
// armed again): both schedulers, once each run.
TEST(Scheduler, EveryRunBeginsByResumingThePlant) {
  struct CountingPlant : Plant {
    explicit CountingPlant(const TorsoConfig& t) : torso(t) {}
    OdeTorso torso;
    int resumed = 0;
    void reset() override { torso.reset(); }
    void advance(const Command& c) override { torso.advance(c); }
    Measurement measure() override { return torso.measure(); }
    double period() const override { return torso.period(); }
    Disturbable* disturbable() override { return &torso; }
    void resume() override { ++resumed; }
  };
  TorsoConfig torso = load_torso_config(std::string(ROBIAN_RESOURCES) + "/plant/robian-torso.json");
  CountingPlant plant(torso);
  ControllerConfig k;
  k.weight_N = torso.total_mass() * torso.gravity;
  BalanceController controller(k, initial_parameters(k.spec, InitRanges{}, 1));
  RunPlan plan;
  plan.seconds = 0.05;
  plan.realtime_privileges = false;
  run_lockstep(plant, controller, Schedule{}, plan);
  EXPECT_EQ(plant.resumed, 1);
  run_realtime(plant, controller, Schedule{}, plan);
  EXPECT_EQ(plant.resumed, 2);
}

}  // namespace
}  // namespace robian
