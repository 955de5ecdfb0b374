// The live engine a supervisor drives: start, pushes, live settings, pause and resume, stop.
// Real time, so only counts and event order are asserted, never durations.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "plant/link/link_plant.h"
#include "runtime/session.h"
#include "tests/plant/link/board_thread.h"

namespace robian {
namespace {

ExperimentConfig quiet_config() {
  ExperimentConfig c = load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
  c.torso.sensor.force_noise_N = 0.0;
  return c;
}

using testing::wait_until;

TEST(EngineSession, PushesReachThePlantAndShowInTheTelemetry) {
  EngineSession session(quiet_config());
  session.set_scheduled_pushes(false);
  RecordStream<StepSample>::Reader samples(session.controller().streams().samples);
  session.start();
  EXPECT_TRUE(session.running());
  wait_until([&] { return session.plant_time() > 0.2; });
  ASSERT_TRUE(session.push(Axis::kZ, -12.0, 0.2));
  double strongest = 0.0, external = 0.0;
  wait_until([&] {
    samples.drain([&](const StepSample& s) {
      external = std::min(external, s.external[2]);
      strongest = std::min(strongest, s.force[2]);
    });
    return external < 0.0 && strongest < -1.0;
  });
  session.pause();
  EXPECT_FALSE(session.running());
  EXPECT_DOUBLE_EQ(external, -12.0);  // the push, as applied
  EXPECT_LT(strongest, -1.0);         // and the sensor felt it
  EXPECT_FALSE(session.push(Axis::kX, std::nan(""), 0.1));
  EXPECT_FALSE(session.push(Axis::kX, 5.0, 0.0));
}

// Over a board, the pushes are the people's around the robot: the session makes none, and
// reports none as applied (its schedule once showed on the external-force scope, though the
// robot never felt it).
TEST(EngineSession, OverABoardNoPushIsMadeOrReported) {
  testing::BoardThread board;
  ExperimentConfig c = quiet_config();
  c.pushes.start_s = 0.0;  // the schedule would push at once
  EngineSession session(c, [&] {
    LinkOptions o;
    o.board = board.server.endpoint();
    auto plant = std::make_unique<LinkPlant>(o);
    plant->connect();
    return plant;
  });
  ASSERT_TRUE(session.scheduled_pushes());
  RecordStream<StepSample>::Reader samples(session.controller().streams().samples);
  session.start();
  EXPECT_FALSE(session.push(Axis::kZ, -12.0, 0.2));
  long steps = 0;
  double strongest = 0.0;
  wait_until(
      [&] {
        samples.drain([&](const StepSample& s) {
          ++steps;
          for (double f : s.external) strongest = std::max(strongest, std::abs(f));
        });
        // Past the schedule's first phase, and enough steps seen (ThreadSanitizer beside stress-ng:
        // 92 in the first 3 s once).
        return session.plant_time() > 3.0 && steps > 100;
      },
      15.0);
  session.pause();
  EXPECT_GT(steps, 100);
  EXPECT_EQ(strongest, 0.0);
  EXPECT_GT(session.plant_time(), 3.0);  // the board's clock still reaches the session
}

// The stages switch on the engine's clock, not on an observer's: no parameter update lands in
// a step of the stand stage, and none after the learning stage (its last publication aside).
TEST(EngineSession, TheExperimentsStagesSwitchOnThePlantsClock) {
  ExperimentConfig c = quiet_config();
  c.stand_s = 0.3;
  c.learn_s = 1.0;  // some ten learning iterations, even under ThreadSanitizer on a loaded machine
  EngineSession session(c);
  EXPECT_EQ(session.stage(), Stage::kFree);
  session.start_experiment();
  EXPECT_EQ(session.stage(), Stage::kStand);
  EXPECT_FALSE(session.controller().learning());
  RecordStream<StepSample>::Reader samples(session.controller().streams().samples, true);
  double first_update = -1.0, last_change = -1.0;
  std::uint64_t last_version = 0;
  bool saw_learn = false;
  wait_until(
      [&] {
        samples.drain([&](const StepSample& s) {
          if (s.version != last_version) {
            if (first_update < 0) first_update = s.time;
            last_change = s.time;
            last_version = s.version;
          }
        });
        saw_learn = saw_learn || session.stage() == Stage::kLearn;
        return session.plant_time() > 1.8;
      },
      10.0);
  session.pause();
  EXPECT_TRUE(saw_learn);
  EXPECT_EQ(session.stage(), Stage::kSteer);
  EXPECT_FALSE(session.controller().learning());
  ASSERT_GT(session.controller().counters().applied.load(), 0u);
  EXPECT_GE(first_update, 0.3);  // nothing learnt while standing
  // The last set published by the learning stage's last iteration reaches P a learning period
  // (0.1 s) after its end, more on a loaded machine (an iteration begun in time and preempted):
  // three periods of margin; nothing after.
  EXPECT_LE(last_change, 1.3 + 0.3);
  session.stop();
  EXPECT_EQ(session.stage(), Stage::kFree);
}

// Over a board the stages count from the experiment's first step, not from the board's start:
// a board up for longer than the stand and learning stages together still gets both.
TEST(EngineSession, OverABoardTheStagesCountFromTheExperimentsStart) {
  testing::BoardThread board;
  std::this_thread::sleep_for(std::chrono::milliseconds(3500));  // the board's clock is past 3.3 s
  ExperimentConfig c = quiet_config();
  c.stand_s = 0.3;
  // Under ThreadSanitizer in the loaded suite (`ctest -j2` beside stress-ng), a 0.6 s stage and
  // once in eight runs a 1.5 s one ended no learning iteration.
  c.learn_s = 3.0;
  EngineSession session(c, [&] {
    LinkOptions o;
    o.board = board.server.endpoint();
    o.rearm = RearmPolicy::kAfterHold;
    // The board's thread starved past 30 ms (ThreadSanitizer beside stress-ng) would count as
    // a lost link, and every loss restarts the learner's window: once, nothing was learnt in
    // the 1.5 s stage. This test is about the stages' clock, not about losses.
    o.lost_after_periods = 1000;
    auto plant = std::make_unique<LinkPlant>(o);
    plant->connect();
    return plant;
  });
  session.start_experiment();
  // The learning stage is seen in what it did, from the samples (a poll of the stage, under
  // ThreadSanitizer on a loaded machine, once missed a 0.6 s stage whole).
  RecordStream<StepSample>::Reader samples(session.controller().streams().samples, true);
  double first_update = -1.0;  // the board's time of the first step with learnt parameters
  std::uint64_t first_version = 0;
  wait_until([&] { return session.experiment_origin() > 3.3; });
  const double origin = session.experiment_origin();
  EXPECT_GT(origin, 3.3);       // the board's time at the experiment's first step
  double steering_from = -1.0;  // the experiment's time when steering was first seen
  wait_until(
      [&] {
        samples.drain([&](const StepSample& s) {
          if (first_version == 0) first_version = s.version;
          if (first_update < 0 && s.version != first_version) first_update = s.time;
        });
        if (steering_from < 0 && session.stage() == Stage::kSteer)
          steering_from = session.plant_time() - origin;
        return session.plant_time() - origin > 3.6;
      },
      15.0);
  session.pause();
  // It learnt, after the stand stage.
  const auto& k = session.controller().counters();
  EXPECT_GT(k.applied.load(), 0u) << k.propagations.load() << " propagations, "
                                  << k.learning_iterations.load() << " learning iterations, "
                                  << k.link_lost_steps.load() << " steps of a lost link";
  EXPECT_GE(first_update - origin, 0.3);
  // Counted from the board's own start, the stages would have been over at the first step:
  // steering from 0. Polling only ever sees a switch late, never early.
  EXPECT_GE(steering_from, 3.3 - 0.02);
  EXPECT_EQ(session.stage(), Stage::kSteer);
  EXPECT_FALSE(session.controller().learning());
}

// A live session on the biped steers with the loop model the file asks to identify, as the
// experiment and a steer-only run do: the one its stand stage finds (the rocking's base mode),
// not the bolted trunk's, whose loop the initial network can set oscillating on the biped. A file
// that identifies nothing keeps its model.
TEST(EngineSession, OnTheBipedTheLiveLoopModelIsTheIdentifiedOne) {
  const ExperimentConfig biped = load_experiment(ROBIAN_RESOURCES "/experiments/biped.json");
  ASSERT_TRUE(biped.identify_loop);
  const EngineSession session(biped);
  const ControllerConfig identified = steering_settings(biped);
  const TorsoConfig& model = session.controller().config().model_torso;
  for (int a : {0, 2}) {
    EXPECT_GT(model.base_mode[a].frequency_hz, 4.0) << a;  // measured: 5.6 and 5.9 Hz (docs/plant.md)
    EXPECT_EQ(model.base_mode[a].frequency_hz, identified.model_torso.base_mode[a].frequency_hz) << a;
    EXPECT_EQ(model.mass[a], identified.model_torso.mass[a]) << a;
  }
  EXPECT_EQ(model.command_delay_s, identified.model_torso.command_delay_s);
  const ExperimentConfig torso = quiet_config();
  ASSERT_FALSE(torso.identify_loop || torso.identify_delay);
  const EngineSession bolted(torso);
  EXPECT_EQ(bolted.controller().config().model_torso.base_mode[0].frequency_hz, 0.0);
  EXPECT_EQ(bolted.controller().config().model_torso.mass,
            controller_config(torso, torso.controller.error_mode).model_torso.mass);
}

TEST(EngineSession, PauseKeepsTheStateAndStopStartsOver) {
  EngineSession session(quiet_config());
  session.start();
  wait_until([&] { return session.controller().counters().applied.load() >= 3; });
  session.pause();
  const double paused_at = session.plant_time();
  const std::uint64_t version = session.controller().parameter_version();
  EXPECT_GT(paused_at, 0.0);
  EXPECT_GE(version, 3u);

  LearnerSettings s = session.controller().learner_settings();
  s.window = 20;
  session.controller().set_learner_settings(s);
  session.start();
  wait_until([&] {
    return session.plant_time() > paused_at + 0.3 && session.controller().effective_window() == 20;
  });
  EXPECT_GT(session.plant_time(), paused_at);  // resumed, not restarted
  EXPECT_EQ(session.controller().effective_window(), 20);
  EXPECT_GT(session.controller().parameter_version(), version);

  // Stop starts over in place: the same plant, controller and streams, a reader of them reading
  // on into the next run, which starts from rest with the initial network and the file's W_T.
  const auto generation = session.generation();
  BalanceController* const controller = &session.controller();
  EngineStreams* const streams = &session.controller().streams();
  Plant* const plant = &session.plant();
  RecordStream<StepSample>::Reader samples(session.controller().streams().samples, true);
  RecordStream<TaskEvent>::Reader events(session.controller().streams().propagation_events, true);
  session.stop();
  EXPECT_FALSE(session.running());
  EXPECT_EQ(session.generation(), generation + 1);
  EXPECT_EQ(session.plant_time(), 0.0);
  EXPECT_EQ(session.controller().parameter_version(), 0u);
  EXPECT_EQ(session.controller().counters().propagations.load(), 0u);
  EXPECT_EQ(session.controller().effective_window(), session.config().controller.learner.window);
  EXPECT_EQ(&session.controller(), controller);
  EXPECT_EQ(&session.controller().streams(), streams);
  EXPECT_EQ(&session.plant(), plant);
  const Parameters initial =
      initial_parameters(session.config().controller.spec, session.config().init, session.config().seed);
  EXPECT_EQ(session.controller().parameters().flat(), initial.flat());
  samples.drain([](const StepSample&) {});  // the run before the Stop's tail
  events.drain([](const TaskEvent&) {});
  session.start();
  wait_until([&] { return session.controller().counters().propagations.load() >= 20; });
  session.pause();
  std::vector<StepSample> after;
  samples.drain([&](const StepSample& sample) { after.push_back(sample); });
  std::size_t p_events = 0;
  events.drain([&](const TaskEvent&) { ++p_events; });
  ASSERT_GE(after.size(), 10u);
  EXPECT_LT(after.front().time, 0.05);  // the new run's, from the plant at rest
  EXPECT_EQ(after.front().version, 0u);
  EXPECT_GE(p_events, 10u);
}

}  // namespace
}  // namespace robian
