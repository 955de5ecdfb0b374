#include "runtime/session.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "runtime/references.h"

namespace robian {

EngineSession::EngineSession(const ExperimentConfig& config, PlantFactory plant_factory)
    : config_(config), plant_factory_(std::move(plant_factory)) {
  config_.validate();
  const TorsoConfig torso = experiment_torso(config_);
  // The torso on its own clock, as the robot is; a board (the factory's plant) is connected once
  // and kept: it cannot be put back at rest from here, and reconnecting could fail on a Stop.
  if (!plant_factory_) {
    auto clocked = std::make_unique<ClockedPlant>(make_plant(PlantConfig{torso, config_.legs}));
    clocked_ = clocked.get();
    plant_ = std::move(clocked);
  } else {
    plant_ = plant_factory_();
  }
  // On a simulated plant, the loop model the file asks to identify (error.model.identify_loop,
  // identify_delay) is found as a steer-only run finds it: the stand stage, in lockstep on a plant
  // of its own (half a second here on the biped). Over a board the file's model stands: the
  // board's robot cannot stand for it from here (the experiment identifies on it, §6).
  const ControllerConfig k =
      plant_factory_ ? controller_config(config_, config_.controller.error_mode) : steering_settings(config_);
  controller_ =
      std::make_unique<BalanceController>(k, initial_parameters(k.spec, config_.init, config_.seed));
  requests_ = std::make_unique<RecordStream<PushRequest>>(64);
  request_reader_ = std::make_unique<RecordStream<PushRequest>::Reader>(*requests_, true);
  restart_pushes();
  executor_ = make_executor();
}

EngineSession::~EngineSession() = default;  // the executor, last made, goes first: its threads end

void EngineSession::restart_pushes() {
  // The experiment's schedule, repeated for as long as the session runs, from its start.
  PushScheduleConfig p = config_.pushes;
  p.length_s = std::min(1e6, p.longest_length_s());
  scheduled_ = PushSchedule(p);
  live_ = PushSchedule();
  request_reader_->drain([](const PushRequest&) {});  // asked before the Stop: not for the new run
  plant_time_.store(0.0);
  stages_.reset();
  stage_.store(Stage::kFree);
  origin_.store(0.0);
}

void EngineSession::start() {
  std::lock_guard lock(command_mutex_);
  executor_->start();
}

void EngineSession::start_experiment() {
  std::lock_guard lock(command_mutex_);
  executor_->pause();
  stages_.emplace(config_);
  origin_known_ = false;
  origin_.store(plant_time_.load(std::memory_order_relaxed));  // until its first step says
  stage_.store(Stage::kStand);
  controller_->set_learning(false);
  executor_->start();
}

// The stage at the plant's time t: on a change, the controller's learning with it. Called on
// the thread that applies the pushes (the plant's clock, or P for a board). The stages count
// from the experiment's first step: a board's clock runs from its own start, not ours.
void EngineSession::follow_stages(double t) {
  if (!stages_) return;
  if (!origin_known_) {
    origin_known_ = true;
    origin_.store(t, std::memory_order_release);
  }
  const Stage now = stages_->at(t - origin_.load(std::memory_order_relaxed));
  if (now == stage_.load(std::memory_order_relaxed)) return;
  controller_->set_learning(StagePlan::learning(now));
  stage_.store(now, std::memory_order_release);
}

// The engine's threads for the session's life: made here, parked by pause() and stop().
std::unique_ptr<RealtimeExecutor> EngineSession::make_executor() {
  RunPlan plan;
  plan.seconds = std::numeric_limits<double>::infinity();  // until paused
  plan.learn = true;
  // The simulated torso applies the pushes on its own thread; an emulated board that takes ours
  // is pushed as the torso is (the scheduler asks it at every step). A robot's pushes are the
  // people's around it, never ours: none is applied or reported, only the board's clock is kept.
  plan.disturbance = [this](double t) {
    request_reader_->drain(
        [&](const PushRequest& r) { live_.push_now(static_cast<Axis>(r.axis), r.force_N, r.duration_s, t); });
    std::array<double, 3> f = live_.force_at(t);
    if (scheduled_on_.load(std::memory_order_relaxed)) {
      const auto s = scheduled_.force_at(t);
      for (int a = 0; a < 3; ++a) f[a] += s[a];
    }
    return f;
  };
  // The plant's clock and the experiment's stages follow the measurements, on the propagation
  // thread, whoever applies the pushes.
  plan.on_measurement = [this](const Measurement& m, const std::array<double, 3>&) {
    plant_time_.store(m.time, std::memory_order_relaxed);
    follow_stages(m.time);
  };
  plan.clocked_plant = clocked_;
  return std::make_unique<RealtimeExecutor>(*plant_, *controller_, config_.schedule, std::move(plan));
}

void EngineSession::pause() {
  std::lock_guard lock(command_mutex_);
  executor_->pause();
}

void EngineSession::stop() {
  std::lock_guard lock(command_mutex_);
  executor_->pause();
  // Everything in place: the torso back at rest (a board stays as it is), the controller reset
  // with a network drawn afresh, the telemetry's streams going on, the threads parked for a
  // fresh run.
  if (clocked_) clocked_->reset();
  controller_->reset(initial_parameters(controller_->config().spec, config_.init, config_.seed));
  restart_pushes();
  executor_->rewind();
  generation_.fetch_add(1, std::memory_order_acq_rel);
}

bool EngineSession::push(Axis axis, double force_N, double duration_s) {
  if (!takes_pushes()) return false;  // a robot's board: its pushes are not ours to make
  if (!std::isfinite(force_N) || !(duration_s > 0) || !std::isfinite(duration_s)) return false;
  std::lock_guard lock(command_mutex_);
  requests_->write(PushRequest{force_N, duration_s, static_cast<std::uint64_t>(axis)});
  return true;
}

std::vector<std::string> EngineSession::warnings() const { return executor_->warnings(); }

}  // namespace robian
