#include "runtime/experiment.h"

#include "runtime/clocked_plant.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <thread>

#include "base/format.h"
#include "base/monotonic_clock.h"
#include "plant/link/link_plant.h"
#include "plant/ode_torso.h"
#include "reference/reference_controllers.h"
#include "runtime/force_stats.h"
#include "runtime/references.h"
#include "runtime/stages.h"
#include "runtime/trace.h"

namespace robian {
namespace {

// One run of the learned controller on a plant: the scheduler chosen by `realtime`, the
// trace and statistics drained on the observer.
struct ControllerRun {
  const ExperimentConfig& config;
  StagePlan stages;
  bool realtime;
  TraceWriter* trace;
  const std::function<void(const std::string&, double)>* progress;
  const std::atomic<bool>* stop;
  const std::function<void(const StepSample&, double, int)>* on_sample = nullptr;
  LearningWriter* learning = nullptr;  // the primary mode's learning record
  const std::function<void(const LearnSample&, double)>* on_learn = nullptr;
  // The push schedule's clock starts at the plant's time when the stand (for the learning stage
  // too: its schedule includes the stand) or the steering begins: 0 on a fresh torso, the board's
  // time over the link.
  double schedule_origin = 0.0;

  // One stage of the plan: its length, learning on or off, its name and trace number; the
  // learning stage also closes the learning curve's windows.
  // `clocked`: the plant as a torso on its own clock, if it is one (PlantSource made it).
  RunResult run(Plant& plant, ClockedPlant* clocked, BalanceController& controller, PushSchedule* pushes,
                Stage stage, ForceAccumulator& stats, double trace_offset, const std::string& suffix,
                ModeResult& result, std::vector<StepSample>* keep = nullptr) {
    const double seconds = stages.length(stage);
    const bool learn = StagePlan::learning(stage), curve = stage == Stage::kLearn;
    const std::string name = std::string(StagePlan::name(stage)) + suffix;
    controller.set_learning(learn);
    EngineStreams& streams = controller.streams();  // this stage's records: read from now
    RecordStream<StepSample>::Reader samples(streams.samples, true);
    RecordStream<LearnSample>::Reader learn_samples(streams.learn_samples, true);
    RecordStream<TaskEvent>::Reader p_events(streams.propagation_events, true),
        l_events(streams.learning_events, true);
    const double t_begin = plant.measure().time;
    if (stage != Stage::kLearn) {
      schedule_origin = t_begin;
    } else if (const double from_stand = t_begin - stages.length(Stage::kStand);
               std::abs(from_stand - schedule_origin) > 0.5 * config.schedule.sensor_period_s) {
      // The learning schedule goes on from the stand's end: a board's clock ran on between the
      // two stages (the identification, a new controller), a fresh torso's did not.
      schedule_origin = from_stand;
    }
    const double origin = schedule_origin;
    if (pushes) stats.pushes = &pushes->pushes(), stats.push_origin = origin;
    double next_window = t_begin + config.learning_curve_window_s;
    if (curve) {  // the hook runs on the propagation thread: no allocation there
      const auto windows = static_cast<std::size_t>(seconds / config.learning_curve_window_s) + 2;
      stats.curve_t.reserve(windows);
      for (auto& c : stats.curve) c.reserve(windows);
    }
    RunPlan plan;
    plan.seconds = seconds;
    plan.learn = learn;
    plan.disturbance = pushes_of(pushes, origin);
    // In real time a simulated torso runs on its own clock and applies the pushes itself.
    if (clocked && realtime) plan.clocked_plant = clocked;
    plan.on_measurement = [&](const Measurement& m, const std::array<double, 3>&) {
      stats.add(m);
      if (curve && m.time >= next_window - 1e-9) {
        stats.close_window(m.time - t_begin);
        next_window += config.learning_curve_window_s;
      }
    };
    auto drain = [&] {
      samples.drain([&](const StepSample& s) {
        if (trace) trace->write(s, trace_offset, static_cast<int>(stage));
        if (on_sample && *on_sample) (*on_sample)(s, s.time + trace_offset, static_cast<int>(stage));
        if (keep) keep->push_back(s);
      });
      learn_samples.drain([&](const LearnSample& s) {
        if (learning) learning->write(s, trace_offset);
        if (on_learn && *on_learn) (*on_learn)(s, s.time + trace_offset);
      });
      p_events.drain([&](const TaskEvent& e) { result.timing.add(e); });
      l_events.drain([&](const TaskEvent& e) { result.timing.add(e); });
    };
    // A trace that can no longer be written (a full disk) ends the run at the next observation,
    // not after the rest of the experiment.
    auto trace_failed = [&] {
      return (trace && !trace->error().empty()) || (learning && !learning->error().empty());
    };
    plan.observer = [&](double at) {
      drain();
      if (progress && *progress) (*progress)(name, std::min(1.0, at / seconds));
      return !(stop && stop->load()) && !trace_failed();
    };
    plan.observe_every_s = realtime ? 0.05 : 0.1;
    const RunResult r = realtime ? run_realtime(plant, controller, config.schedule, plan)
                                 : run_lockstep(plant, controller, config.schedule, plan);
    drain();
    if (stop && stop->load()) throw ExperimentInterrupted();
    if (trace_failed()) {  // throws its error, the file cut to its last whole row
      if (trace) trace->finish();
      if (learning) learning->finish();
    }
    if (curve) stats.close_window(plant.measure().time - t_begin);
    result.lost_telemetry += samples.lost() + learn_samples.lost() + p_events.lost() + l_events.lost();
    for (const auto& w : r.warnings)
      if (std::find(result.warnings.begin(), result.warnings.end(), w) == result.warnings.end())
        result.warnings.push_back(w);
    return r;
  }
};

// The plant of a learned-controller run: a fresh ODE torso each time (in real time on its own
// clock, as the robot would be), or the options' (a board over the link), made once and kept for
// every stage: a board has one session, and its torso is the robot's, never fresh.
class PlantSource {
 public:
  PlantSource(const ExperimentConfig& c, const ExperimentOptions& o, bool realtime)
      : config_(c), options_(o), realtime_(realtime) {}
  Plant& next() {
    clocked_ = nullptr;
    if (options_.plant_factory) {
      if (!link_) link_ = options_.plant_factory();
      return *link_;
    }
    auto torso = make_plant(experiment_plant(config_));
    if (realtime_) {
      auto clocked = std::make_unique<ClockedPlant>(std::move(torso));
      clocked_ = clocked.get();
      torso_ = std::move(clocked);
    } else {
      torso_ = std::move(torso);
    }
    return *torso_;
  }
  // The last next()'s plant as a torso on its own clock (real time), else nullptr.
  ClockedPlant* clocked() const { return clocked_; }

 private:
  const ExperimentConfig& config_;
  const ExperimentOptions& options_;
  bool realtime_;
  std::unique_ptr<Plant> link_, torso_;
  ClockedPlant* clocked_ = nullptr;
};

struct ModeRun {
  ModeResult result;
  double simulated_s = 0.0, wall_s = 0.0;
};

// A board's torso carries on between stages: its masses are where the learnt network left them,
// and the steering controller's first commands would move them at once, inside the steering's
// figures (over robian-board, seed 12: peaks of 42 / 89 / 41 N against 17 / 12 / 17 N in
// lockstep). Steering starts from rest, as on a fresh torso: the masses back at neutral and
// settled first, unmeasured.
constexpr double kSettle_s = 2.0;
void settle_at_neutral(Plant& plant, const ControllerConfig& settings, const Parameters& network,
                       const Schedule& schedule, const std::atomic<bool>* stop) {
  BalanceController hold(settings, network);
  hold.set_learning(false);
  hold.hold_at_neutral();
  RunPlan plan;
  plan.seconds = kSettle_s;
  plan.learn = false;
  plan.observer = [stop](double) { return !(stop && stop->load()); };
  run_realtime(plant, hold, schedule, plan);
  if (stop && stop->load()) throw ExperimentInterrupted();
}

// The stand stage on `plant`. With identification, the excitation for all but its last second,
// then the loop model the plant's response implies, into `settings`: learning and steering use it.
RunResult stand_stage(ControllerRun& stages, Plant& plant, ClockedPlant* clocked,
                      BalanceController& controller, PushSchedule* pushes, ForceAccumulator& stats,
                      const std::string& suffix, ControllerConfig& settings, ModeResult& result) {
  const ExperimentConfig& c = stages.config;
  const bool identify = c.identify_loop || c.identify_delay;
  std::vector<StepSample> samples;
  if (identify) {
    if (c.stand_s < 2.0)
      throw std::invalid_argument(cat(c.identify_loop ? "identify_loop" : "identify_delay",
                                      ": the stand stage is ", c.stand_s,
                                      " s; identification needs at least 2 s of it"));
    const double period = c.schedule.propagation_period_s();
    controller.set_excitation(ExperimentConfig::kIdentifyAmplitude,
                              static_cast<std::uint64_t>(std::lround((c.stand_s - 1.0) / period)));
  }
  const RunResult run = stages.run(plant, clocked, controller, pushes, Stage::kStand, stats, 0.0, suffix,
                                   result, identify ? &samples : nullptr);
  if (identify) {
    TorsoConfig model = settings.model_torso;
    model.command_period_s = model.step_s * settings.sensor_steps_per_propagation();
    const IdentifiedDelay found = identify_command_delay(
        model, settings.sensor_steps_per_propagation(), samples,
        std::min(TorsoConfig::kMaxCommandDelaySteps,
                 static_cast<int>(std::lround(ExperimentConfig::kIdentifyMaxDelay_s / model.step_s))),
        c.identify_loop);
    result.identified = found;
    settings.model_torso.command_delay_s = found.delay_s;
    for (int a = 0; a < 3; ++a) {
      settings.model_torso.actuator[a].bandwidth_hz *= found.bandwidth_scale[a];
      settings.model_torso.mass[a] *= found.mass_scale[a];
      settings.model_torso.base_mode[a] = found.base_mode[a];
    }
    // (The controller that stood is not the one that learns or steers: its gaps are counted here.)
    record_gaps(controller, result);
  }
  return run;
}

ModeRun run_mode(const ExperimentConfig& c, ErrorMode mode, bool realtime, const ExperimentOptions& options,
                 TraceWriter* trace, LearningWriter* learning,
                 const std::function<void(const std::string&, double)>* progress) {
  ModeRun out;
  ModeResult& result = out.result;
  result.mode = mode;
  ControllerConfig settings = controller_config(c, mode);  // identification may set its delay
  ControllerRun runner{c, StagePlan(c), realtime, trace, progress, options.stop};
  if (trace) {  // the primary mode's run (the traced one)
    runner.on_sample = &options.on_sample;
    runner.learning = learning;
    runner.on_learn = &options.on_learn;
  }
  const double weight = c.torso.total_mass() * c.torso.gravity;
  const std::string suffix = mode == ErrorMode::kPaper ? "" : cat(" (", to_string(mode), ")");

  PlantSource plants(c, options, realtime);
  const bool identify = c.identify_loop || c.identify_delay;
  // A board's pushes are its own, unless it takes the experiment's.
  auto experiment_pushes = [&](PushSchedule& schedule) {
    return options.plant_factory && !options.plant_takes_pushes ? nullptr : &schedule;
  };
  Parameters network;
  if (options.steer_network) {
    network = *options.steer_network;
    if (identify) {
      // The steering's loop model (its push estimate's) is the plant's, found as the learning
      // run found it: the same stand, with the initial network, on a torso of its own.
      Plant& plant = plants.next();
      PushSchedule schedule(learning_schedule(c));
      ForceAccumulator stand_stats;
      stand_stats.weight = weight;
      BalanceController standing(settings, initial_parameters(settings.spec, c.init, c.seed));
      ControllerRun untraced{c,       StagePlan(c), realtime,
                             nullptr, progress,     options.stop};  // steering's trace only
      const RunResult run = stand_stage(untraced, plant, plants.clocked(), standing,
                                        experiment_pushes(schedule), stand_stats, suffix, settings, result);
      out.simulated_s += run.simulated_s;
      out.wall_s += run.wall_s;
    }
  } else {
    // Stand, then learn, on one torso; the network is frozen at the end.
    const Parameters initial = options.initial_network ? *options.initial_network
                                                       : initial_parameters(settings.spec, c.init, c.seed);
    auto learner = std::make_unique<BalanceController>(settings, initial);
    Plant& plant = plants.next();
    PushSchedule schedule(learning_schedule(c));
    PushSchedule* pushes = experiment_pushes(schedule);
    ForceAccumulator stand_stats, learn_stats;
    stand_stats.weight = learn_stats.weight = weight;
    const RunResult stand_run =
        stand_stage(runner, plant, plants.clocked(), *learner, pushes, stand_stats, suffix, settings, result);
    // The learner starts afresh on the model the stand stage found.
    if (identify) learner = std::make_unique<BalanceController>(settings, initial);
    BalanceController& controller = *learner;
    const RunResult learn = runner.run(plant, plants.clocked(), controller, pushes, Stage::kLearn,
                                       learn_stats, 0.0, suffix, result);
    controller.set_learning(false);
    network = controller.frozen_parameters();
    result.learning_balance = learn_stats.balance;
    result.curve_t = learn_stats.curve_t;
    result.curve_rms = learn_stats.curve;
    record_learning(controller, settings.replay.has_value(), result);
    out.simulated_s += stand_run.simulated_s + learn.simulated_s;
    out.wall_s += stand_run.wall_s + learn.wall_s;
  }
  result.network = network;

  // Steering: the frozen network on a fresh torso, from rest, under the steering schedule. A
  // learning stage that ended with the guard holding has no network the guard trusts: the
  // steering holds the masses too, as the guard promised (the network is still stored).
  BalanceController controller(settings, network);
  controller.set_learning(false);
  if (result.guard_held_at_end) {
    controller.hold_at_neutral();
    result.warnings.push_back(
        "the fallback guard was holding the masses at neutral when learning ended (nothing it judged was "
        "within its limit): steering holds them too; network.json is the last learnt set, not used");
  }
  Plant& plant = plants.next();
  if (options.plant_factory) settle_at_neutral(plant, settings, network, c.schedule, options.stop);
  PushSchedule schedule(steering_schedule(c));
  PushSchedule* pushes = experiment_pushes(schedule);
  ForceAccumulator steer_stats;
  steer_stats.weight = weight;
  const double offset = options.steer_network ? 0.0 : runner.stages.start(Stage::kSteer);
  const RunResult steer = runner.run(plant, plants.clocked(), controller, pushes, Stage::kSteer, steer_stats,
                                     offset, suffix, result);
  result.non_finite += controller.counters().non_finite_outputs;
  record_gaps(controller, result);
  result.steering_trip_windows = controller.counters().trip_windows;
  result.steering_trips = controller.counters().trips;
  result.steering_trip_max_ratio = controller.counters().trip_max_ratio;
  result.steering_oscillation_probes = controller.counters().oscillation_probes;
  result.steering_oscillation_trips = controller.counters().oscillation_trips;
  result.steering_fall_trips = controller.counters().fall_trips;
  if (result.steering_trips > 0)
    result.warnings.push_back(cat(
        "the trip held the masses at neutral while the frozen network steered (",
        result.steering_oscillation_trips > 0 ? "the oscillation watch found the loop oscillating on its own"
        : result.steering_fall_trips > 0
            ? "the robot fell under the network (the fall trip)"
            : "its forces were worse than the encoders' estimate of no control allows",
        "): the steering figures are partly the held masses'"));
  result.steering = steer_stats.figures();
  if (std::optional<LinkReport> link = plant.link_report()) {
    result.link = LinkSummary{std::move(*link), pushes != nullptr};
  }
  out.simulated_s += steer.simulated_s;
  out.wall_s += steer.wall_s;
  return out;
}

}  // namespace

ControllerConfig steering_settings(const ExperimentConfig& c) {
  ControllerConfig settings = controller_config(c, c.controller.error_mode);
  if (!c.identify_loop && !c.identify_delay) return settings;
  ControllerRun stages{c, StagePlan(c), false, nullptr, nullptr, nullptr};
  const std::unique_ptr<Plant> plant = make_plant(experiment_plant(c));
  PushSchedule schedule(learning_schedule(c));
  ForceAccumulator stats;
  stats.weight = c.torso.total_mass() * c.torso.gravity;
  ModeResult result;
  BalanceController standing(settings, initial_parameters(settings.spec, c.init, c.seed));
  stand_stage(stages, *plant, nullptr, standing, &schedule, stats, "", settings, result);
  return settings;
}

ExperimentReport run_experiment(const ExperimentConfig& base, const ExperimentOptions& options) {
  ExperimentConfig c = base;
  c.validate();
  if (options.steer_network) {
    validate_parameters(controller_config(c, c.controller.error_mode).spec, *options.steer_network);
    c.compare_mode.reset();
  }
  if (options.plant_factory && !options.realtime)
    throw std::invalid_argument("a board over the link runs in real time only (--realtime)");
  if (options.plant_takes_pushes)  // the board would refuse a larger push as absurd
    for (const auto& [key, schedule] :
         {std::pair<const char*, const PushScheduleConfig*>{"pushes", &c.pushes},
          {"steer_pushes", c.steer_pushes ? &*c.steer_pushes : &c.pushes}})
      for (const PushPhase& phase : schedule->phases)
        if (phase.amplitude_N[1] > link::kMaxPushN)
          throw std::invalid_argument(cat(key, ": an amplitude up to ", phase.amplitude_N[1],
                                          " N; a push message to the board carries at most ", link::kMaxPushN,
                                          " N (--board-pushes)"));
  if (options.initial_network)
    validate_parameters(controller_config(c, c.controller.error_mode).spec, *options.initial_network);

  ExperimentReport report;
  report.realtime = options.realtime;
  report.steer_only = options.steer_network.has_value();
  const double start = monotonic_s();
  TraceWriter trace(options.trace_csv);
  LearningWriter learning(options.learning_csv);

  // Every schedule is drawn (and so checked) before anything runs.
  const PushScheduleConfig learning_pushes = learning_schedule(c);
  try {
    learning_pushes.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(
        cat("the learning stage ends at ", learning_pushes.length_s,
            " s (stand_s + learn_s), which the push schedule does not fit: ", e.what()));
  }
  const PushScheduleConfig steering = steering_schedule(c);
  steering.validate();

  // The references need no learning: they run on their own thread while the learned
  // controller runs. The thread hands its exceptions back, so a failure anywhere is reported
  // once both have stopped.
  // Over the link the pushes are the board's (people's), unknown here: no references then, unless
  // the board takes the experiment's. A compared mode runs in lockstep, never over a board.
  const bool references = (!options.plant_factory || options.plant_takes_pushes) && options.references;
  // The references' traces overlay the learned controller's steering stage.
  const double steer_offset = options.steer_network ? 0.0 : StagePlan(c).start(Stage::kSteer);
  report.references = references;
  if (!references || options.plant_factory) c.compare_mode.reset();
  std::exception_ptr reference_error, primary_error;
  std::optional<ModeRun> compared, primary;
  const double section_start = monotonic_s();
  {
    // The reference thread designs the reflex and runs it and the oracle; this thread runs the
    // learned controller, then none: about the same time each.
    auto run_reference_controllers = [&] {
      if (!references) return;
      try {
        const References r = run_references(c, ReferenceRuns{.none = false,
                                                             .onset_oracle = options.yardsticks,
                                                             .reflex_long = options.yardsticks,
                                                             .learning_curves = options.reference_curves,
                                                             .trace_dir = options.reference_traces,
                                                             .trace_offset_s = steer_offset});
        report.reflex = r.reflex;
        report.reflex_long = r.reflex_long;
        report.onset_oracle = r.onset_oracle;
        report.oracle = r.oracle;
        report.oracle_certified = r.oracle_certified;
        report.reflex_design = r.reflex_design;
        report.reference_curves = r.learning_curves;
      } catch (...) {
        reference_error = std::current_exception();
      }
    };
    std::jthread reference_thread;
    if (!options.single_thread) reference_thread = std::jthread(run_reference_controllers);
    try {
      primary = run_mode(c, c.controller.error_mode, options.realtime, options, &trace, &learning,
                         &options.progress);
      if (references)
        report.none = run_on_steering(
            c, experiment_torso(c), [](const Measurement& m) { return NeutralController{}.command(m); },
            options.reference_traces.empty() ? std::filesystem::path()
                                             : reference_trace_path(options.reference_traces, "none"),
            steer_offset);
    } catch (...) {
      primary_error = std::current_exception();
    }
    if (options.single_thread && !primary_error) run_reference_controllers();
  }  // joined
  const double section_wall = monotonic_s() - section_start;
  for (const auto& e : {primary_error, reference_error})
    if (e) std::rethrow_exception(e);
  // The compared mode afterwards, always in lockstep, so that it does not share the CPU with
  // the primary experiment whose speed is measured.
  if (c.compare_mode)
    compared = run_mode(c, *c.compare_mode, false, options, nullptr, nullptr, &options.progress);
  trace.finish();
  learning.finish();

  report.config = c;
  report.primary = primary->result;
  if (compared) report.compared = compared->result;
  // The speed figure: the primary experiment (stand, learning, steering) and the references'
  // steering runs (none, the reflex, the oracle; with the yardsticks reflex_long and the onset
  // oracle too), in simulated
  // seconds, over the wall time of the whole section (the reflex's design included).
  report.simulated_s =
      primary->simulated_s + (references ? (options.yardsticks ? 5.0 : 3.0) * c.steer_s : 0.0);
  report.wall_s = section_wall;
  report.total_wall_s = monotonic_s() - start;
  return report;
}

}  // namespace robian
