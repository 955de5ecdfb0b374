// The link under faults, through an in-process relay (tests/runtime/fault_relay.h), in real time:
// the controller runs over 5 % loss with jitter, duplication and corruption; no command is
// applied twice or out of order; a blackout holds the board within three command periods and
// the client reconnects. Counts and states are asserted, not durations.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "plant/link/board_server.h"
#include "plant/link/link_plant.h"
#include "runtime/balance_controller.h"
#include "runtime/board_plant.h"
#include "runtime/experiment.h"
#include "runtime/references.h"
#include "runtime/schedulers.h"
#include "tests/plant/link/board_thread.h"
#include "tests/runtime/fault_relay.h"

namespace robian {
namespace {

using namespace std::chrono_literals;

struct Rig {
  Rig()
      : server(TorsoConfig{},
               [] {
                 BoardOptions o;
                 o.watchdog_hold_s = 0.03;  // three command periods
                 o.watchdog_stop_s = 1.0;
                 PushScheduleConfig p;
                 p.start_s = 0.3;
                 p.length_s = 100.0;
                 p.phases = {PushPhase{Axis::kX, 4, {6, 20}, {0.1, 0.3}, {0.3, 0.6}, 0.5}};
                 o.pushes = p;
                 return o;
               }()),
        relay(server.endpoint(), 5) {
    board = std::thread([this] { server.run(stop); });
  }
  ~Rig() {
    stop = true;
    board.join();
  }
  LinkOptions options() const {
    LinkOptions o;
    o.board = relay.endpoint();
    o.connect_timeout_s = 3.0;
    return o;
  }
  BoardServer server;
  testing::FaultRelay relay;
  std::atomic<bool> stop{false};
  std::thread board;
};

TEST(LinkFaults, TheControllerRunsOverFivePercentLossWithJitterDuplicatesAndCorruption) {
  Rig rig;
  rig.relay.set_faults({.loss = 0.05,
                        .burst_start = 0.002,
                        .burst_length = 5,
                        .jitter_s = 0.002,
                        .duplicate = 0.02,
                        .corrupt = 0.01});
  LinkOptions options = rig.options();
  options.rearm = RearmPolicy::kAfterHold;  // a burst longer than the 30 ms watchdog holds the board
  LinkPlant plant(options);
  plant.connect();
  ControllerConfig k;
  k.weight_N = 13.0 * 9.81;
  BalanceController controller(k, initial_parameters(k.spec, InitRanges{}, 3));
  RunPlan plan;
  plan.seconds = 3.0;
  plan.realtime_privileges = false;
  const RunResult r = run_realtime(plant, controller, Schedule{}, plan);
  EXPECT_NEAR(r.simulated_s, 3.0, 1e-9);
  // P runs on the board's time, once per 10 ms of it: 300 over 3 s, one fewer as the run's ends
  // fall in the board's periods, or a few more when the board catches up after a stall of its own
  // (its time then runs ahead of the wall clock for a moment; measured up to 302 under the
  // sanitizers beside the suite at -j2), or one fewer again when a stall of the client's skips an
  // instant (no catching up: measured 298 once, in the suite at -j2).
  const auto propagations = controller.counters().propagations.load();
  EXPECT_GE(propagations, 297u);
  EXPECT_LE(propagations, 306u);
  EXPECT_GT(controller.counters().applied.load(), 5u);  // it learned, over the faulty link
  const auto& board = rig.server.counters();
  const auto& client = plant.counters();
  EXPECT_GT(rig.relay.dropped(), 0u);
  EXPECT_GT(client.lost.load(), 0u);                                     // measurements lost on the way...
  EXPECT_GT(board.malformed.load() + client.malformed.load(), 0u);       // ...corrupted...
  EXPECT_GT(board.commands_stale.load() + client.reordered.load(), 0u);  // ...reordered...
  EXPECT_GT(client.replayed.load(), 0u);  // ...and duplicated: the replay window drops the copies
  // Every command was applied at most once, in order: the board applies a seq only above the
  // last one, so applied + stale + late + dropped never exceeds what was sent.
  EXPECT_LE(board.commands_applied.load(), client.sent.load());
  EXPECT_GT(board.commands_applied.load(), 100u);
  std::printf(
      "client sent %llu, board applied %llu, stale %llu, late %llu; measurements lost %llu, reordered %llu, "
      "duplicated (replayed) %llu\n",
      static_cast<unsigned long long>(client.sent.load()),
      static_cast<unsigned long long>(board.commands_applied.load()),
      static_cast<unsigned long long>(board.commands_stale.load()),
      static_cast<unsigned long long>(board.commands_late.load()),
      static_cast<unsigned long long>(client.lost.load()),
      static_cast<unsigned long long>(client.reordered.load()),
      static_cast<unsigned long long>(client.replayed.load()));
}

TEST(LinkFaults, ABlackoutHoldsTheBoardAndTheClientReconnects) {
  Rig rig;
  LinkPlant plant(rig.options());
  plant.connect();
  Command c;
  c.target = {0.02, 0.0, 0.0};
  auto drive = [&](int ms) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (std::chrono::steady_clock::now() < until) {
      plant.advance(c);
      std::this_thread::sleep_for(1ms);
    }
  };
  // A stall of this thread past the 30 ms hold time (a loaded machine) holds the board too:
  // re-armed until it runs.
  ASSERT_TRUE(testing::drive_until_running(plant, rig.server, c));
  rig.relay.set_faults({.blackout = true});
  const auto holds = rig.server.counters().holds.load();
  drive(300);
  EXPECT_EQ(rig.server.state(), link::BoardState::kHold);  // within its 30 ms watchdog
  EXPECT_GT(rig.server.counters().holds.load(), holds);
  EXPECT_EQ(plant.state(), LinkState::kLost);
  EXPECT_TRUE(plant.measure().status & kStatusLinkLost);
  rig.relay.set_faults({});
  drive(400);  // the plant asks for the session again
  EXPECT_TRUE(testing::drive_until(plant, c, [&] { return plant.state() != LinkState::kLost; }));
  EXPECT_GT(plant.counters().reconnect_attempts.load(), 0u);
  EXPECT_EQ(rig.server.state(), link::BoardState::kHold);  // packets back are not enough
  plant.rearm();
  EXPECT_TRUE(testing::drive_until_running(plant, rig.server, c));
}

TEST(LinkFaults, LateCommandsAreNeverApplied) {
  Rig rig;
  LinkPlant plant(rig.options());
  plant.connect();
  auto drive = [&](int ms) { testing::drive_changing(plant, ms); };
  drive(200);
  // Every command sent from now on is 100 ms late (> the 30 ms hold time): only those sent
  // before may still be applied, however long the board takes to read them.
  const auto sent_before = plant.counters().sent.load();
  rig.relay.set_faults({.delay_s = 0.1});
  drive(300);
  EXPECT_GT(rig.server.counters().commands_late.load(), 0u);
  EXPECT_LE(rig.server.counters().commands_applied.load(), sent_before);
}

}  // namespace
}  // namespace robian

namespace robian {
namespace {

template <class F>
void plant_counters_names(F&& f) {
  LinkCounters().for_each([&](const char* name, const auto&) { f(name); });
}

// The paper's experiment, shortened, over the link at 5 % loss: stand, learn and steer all run
// to their end on the board, with the network learning.
TEST(LinkFaults, TheExperimentCompletesOverFivePercentLoss) {
  Rig rig;
  rig.relay.set_faults({.loss = 0.05, .jitter_s = 0.001});
  ExperimentConfig c = load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
  c.stand_s = 0.5;
  c.learn_s = 2.5;
  c.steer_s = 1.5;
  c.steer_quiet_s = 0.2;
  c.pushes.start_s = 0.6;
  ExperimentOptions o;
  o.realtime = true;
  LinkOptions link = rig.options();
  link.rearm = RearmPolicy::kAfterHold;
  o.plant_factory = [link]() -> std::unique_ptr<Plant> {
    auto plant = std::make_unique<LinkPlant>(link);
    plant->connect();
    return plant;
  };
  const ExperimentReport r = run_experiment(c, o);
  EXPECT_FALSE(r.references);
  // Every P ran: one per 10 ms of the board's time in each of the three stages (one fewer each at
  // most, or a few more when the board catches up after a stall: measured up to 454).
  const auto propagations = r.primary.timing.duration[static_cast<int>(Task::kPropagation)].count();
  EXPECT_GE(propagations, 447u);
  EXPECT_LE(propagations, 460u);
  EXPECT_GT(r.primary.applied, 5u);
  EXPECT_GT(rig.relay.dropped(), 0u);
  // Measured 333-439 of the 450 commands applied (the fewest with the machine loaded): the 5 %
  // lost, and those between a watchdog hold
  // (a stage change, a burst) and the re-arm the client sends when it sees the hold.
  std::printf("board applied %llu commands, %llu holds\n",
              static_cast<unsigned long long>(rig.server.counters().commands_applied.load()),
              static_cast<unsigned long long>(rig.server.counters().holds.load()));
  EXPECT_GT(rig.server.counters().commands_applied.load(), 225u);  // at least half
  const auto j = r.to_json();
  EXPECT_TRUE(j["baseline"].is_null());
  EXPECT_TRUE(j["steering"]["rms_force_N"]["x"].is_number());
  // The link's status in the report: its state and every counter the client keeps.
  ASSERT_TRUE(j.contains("link") && j.at("link").contains("counters"));
  const auto& link_block = j.at("link");
  EXPECT_TRUE(link_block.contains("state") && link_block.at("state").is_string());
  std::size_t counters = 0;
  plant_counters_names([&](const char* name) {
    ++counters;
    EXPECT_TRUE(link_block.at("counters").contains(name) &&
                link_block.at("counters").at(name).is_number_unsigned())
        << name;
  });
  EXPECT_EQ(link_block.at("counters").size(), counters);
  EXPECT_GT(link_block.at("counters").value("sent", std::uint64_t{0}), 400u);
}

// A board that takes the client's pushes (robian-board --client-pushes) is pushed on the
// experiment's own schedule, from the board's time at each stage's start: the same frozen network
// steers the same seed over the link as in lockstep, and the references run beside it.
TEST(LinkPushes, TheExperimentPushesABoardThatTakesThemOnItsOwnSchedule) {
  ExperimentConfig c = load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
  c.steer_s = 4.0;
  c.steer_quiet_s = 0.3;
  const NetworkSpec spec = controller_config(c, c.controller.error_mode).spec;
  Parameters still(spec.size());  // no weights, no biases: the masses stay near neutral
  still.tau().setConstant(1.0);
  c.reseed(11);
  ExperimentOptions o;
  o.steer_network = still;
  o.references = false;
  const ExperimentReport lockstep = run_experiment(c, o);

  BoardOptions b;
  b.client_pushes = true;
  testing::BoardThread board(b, experiment_torso(c));
  ExperimentOptions over = o;
  over.realtime = true;
  over.references = true;
  BoardChoice choice;
  choice.address = board.server.endpoint().to_string();
  choice.client_pushes = true;
  choice.rearm = RearmPolicy::kAfterHold;
  over.plant_factory = board_plant_factory(c, choice);
  over.plant_takes_pushes = true;
  const ExperimentReport link = run_experiment(c, over);
  EXPECT_TRUE(link.references);
  const auto j = link.to_json();
  EXPECT_EQ(j.at("link").at("pushes"), "the experiment's");
  EXPECT_TRUE(j["baseline"]["rms_force_N"]["x"].is_number());
  EXPECT_GT(board.server.counters().pushes_taken.load(), 300u);  // one per command period at least
  // The pushes' X force dominates the steering's: the same within 10 % (measured 0.3-1 %: the link
  // delays each push by its latency, about a board step on loopback).
  const double x_lockstep = lockstep.primary.steering.rms[0], x_link = link.primary.steering.rms[0];
  std::printf("steering X RMS: lockstep %.3f N, over the link %.3f N\n", x_lockstep, x_link);
  EXPECT_GT(x_lockstep, 1.0);
  EXPECT_NEAR(x_link, x_lockstep, 0.1 * x_lockstep);
}

// A board that takes pushes is sent none unless the run asks (the workbench's box unchecked, no
// --board-pushes), and a push beyond what the message carries is clamped and counted.
TEST(LinkPushes, OnlyARunThatAsksPushesAndNoPushExceedsTheMessage) {
  BoardOptions b;
  b.client_pushes = true;
  testing::BoardThread board(b);
  ExperimentConfig c = load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
  BoardChoice choice;
  choice.address = board.server.endpoint().to_string();
  auto plant = board_plant_factory(c, choice)();
  auto& quiet = dynamic_cast<LinkPlant&>(*plant);
  EXPECT_TRUE(quiet.board_takes_pushes());
  EXPECT_FALSE(quiet.takes_pushes());
  EXPECT_EQ(quiet.disturbable(), nullptr);  // nothing of it for a run to push
  quiet.set_external_force({ExternalForce::Body::kTrunk, {50, 0, 0}});
  EXPECT_EQ(quiet.counters().pushes_sent.load(), 0u);

  testing::BoardThread another(b);
  choice.address = another.server.endpoint().to_string();
  choice.client_pushes = true;
  auto pushing = board_plant_factory(c, choice)();
  auto& link = dynamic_cast<LinkPlant&>(*pushing);
  EXPECT_TRUE(link.takes_pushes());
  EXPECT_EQ(link.disturbable(), static_cast<Disturbable*>(&link));
  link.set_external_force({ExternalForce::Body::kTrunk, {5000, 0, -20}});
  EXPECT_EQ(link.counters().pushes_clamped.load(), 1u);
  EXPECT_TRUE(testing::wait_until([&] { return another.server.counters().pushes_taken.load() == 1; }));
  EXPECT_EQ(another.server.counters().malformed.load(), 0u);

  // A schedule whose pushes the message cannot carry is refused before anything runs.
  ExperimentOptions o;
  o.realtime = true;
  o.plant_factory = board_plant_factory(c, choice);
  o.plant_takes_pushes = true;
  c.pushes.toppling_limit_N = 5000;
  c.pushes.phases[0].amplitude_N = {100, 2000};
  try {
    (void)run_experiment(c, o);
    FAIL() << "ran";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("at most 1000 N"), std::string::npos) << e.what();
  }
  // The steering's schedule of its own kind too, named by its key.
  ExperimentConfig steer = load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
  steer.steer_pushes = steer.pushes;
  steer.steer_pushes->toppling_limit_N = 5000;
  steer.steer_pushes->phases[0].amplitude_N = {100, 2000};
  try {
    (void)run_experiment(steer, o);
    FAIL() << "ran";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("steer_pushes: an amplitude up to 2000 N"), std::string::npos)
        << e.what();
  }
}

// Over the link, the robot's path: a biped whose initial network rocks it from foot to foot (seed
// 26; in lockstep the oscillation watch trips it at its first probe) is tripped there too. The
// watch runs in P, on the board's measurements, and needs no estimate of the pushes.
TEST(LinkWatch, ABipedRockingOnItsOwnOverABoardIsTripped) {
#ifdef ROBIAN_SANITIZED
  GTEST_SKIP() << "the biped's learner in real time, three times slower here: the Release tree runs it";
#endif
  ExperimentConfig c = load_experiment(ROBIAN_RESOURCES "/experiments/biped.json");
  c.compare_mode.reset();
  c.reseed(26);
  c.learn_s = 8.0;
  c.steer_s = 1.5;
  ASSERT_GT(c.controller.oscillation_s, 0.0);
  BoardOptions b;
  b.client_pushes = true;
  testing::BoardThread board(b, experiment_plant(c));
  BoardChoice choice;
  choice.address = board.server.endpoint().to_string();
  choice.client_pushes = true;
  ExperimentOptions o;
  o.realtime = true;
  o.plant_factory = board_plant_factory(c, choice);
  o.plant_takes_pushes = true;
  o.references = false;
  const ExperimentReport r = run_experiment(c, o);
  std::printf("over the board: %llu probes, %llu trips, %llu holds\n",
              static_cast<unsigned long long>(r.primary.oscillation_probes),
              static_cast<unsigned long long>(r.primary.oscillation_trips),
              static_cast<unsigned long long>(r.primary.guard_holds));
  EXPECT_GE(r.primary.oscillation_trips, 1u);
}

// Asking a board that does not take pushes to take them fails at connection, naming the fix.
TEST(LinkPushes, ABoardThatTakesNoPushesIsRefusedWhenTheRunNeedsThem) {
  testing::BoardThread board;
  ExperimentConfig c = load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
  BoardChoice choice;
  choice.address = board.server.endpoint().to_string();
  choice.client_pushes = true;
  choice.connect_timeout_s = 2.0;
  try {
    board_plant_factory(c, choice)();
    FAIL() << "connected";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--client-pushes"), std::string::npos) << e.what();
  }
  testing::BoardThread another;  // (the refused client's session holds the first for its stop time)
  choice.address = another.server.endpoint().to_string();
  choice.client_pushes = false;  // without: the board's own pushes, and no push is sent
  auto plant = board_plant_factory(c, choice)();
  auto& link = dynamic_cast<LinkPlant&>(*plant);
  EXPECT_FALSE(link.takes_pushes());
  EXPECT_FALSE(link.board_takes_pushes());
  link.set_external_force({ExternalForce::Body::kTrunk, {50, 0, 0}});
  EXPECT_EQ(link.counters().pushes_sent.load(), 0u);
}

}  // namespace
}  // namespace robian
