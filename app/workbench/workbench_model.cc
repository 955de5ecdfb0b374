#include "app/workbench/workbench_model.h"

#include <algorithm>
#include <stdexcept>

#include "app/support/provenance.h"
#include "engine/network_file.h"

namespace robian {

WorkbenchModel::WorkbenchModel(const ExperimentConfig& config)
    : config_(config), session_(std::make_unique<EngineSession>(config)) {
  attach(false);
}

WorkbenchModel::~WorkbenchModel() {
  (void)stop_recording();
  session_->pause();
}

void WorkbenchModel::attach(bool from_now) {
  // A new session's streams are read from their first record; those of one that started over go
  // on, and are read from now: what the run before the Stop wrote is not this run's.
  EngineSession& s = *session_;
  samples_ = std::make_unique<RecordStream<StepSample>::Reader>(s.controller().streams().samples, from_now);
  learn_samples_ =
      std::make_unique<RecordStream<LearnSample>::Reader>(s.controller().streams().learn_samples, from_now);
  p_events_ = std::make_unique<RecordStream<TaskEvent>::Reader>(s.controller().streams().propagation_events,
                                                                from_now);
  l_events_ =
      std::make_unique<RecordStream<TaskEvent>::Reader>(s.controller().streams().learning_events, from_now);
  generation_ = s.generation();
  timing_ = TimingSummary{};
  shown_stage_ = Stage::kFree;  // the next drain reports the stage the session is in
}

void WorkbenchModel::replace(std::unique_ptr<EngineSession> next, const ExperimentConfig& config) {
  session_ = std::move(next);
  config_ = config;
  attach(false);
  forget_counts();
}

void WorkbenchModel::restarted() {
  attach(true);
  forget_counts();
}

void WorkbenchModel::forget_counts() {
  applied_at_save_ = 0;
  window_ = 0;
  last_propagations_ = 0;
}

WorkbenchModel::Changes WorkbenchModel::drain(const SampleSink& sample, const EventSink& event,
                                              const LearnSink& learn) {
  Changes changes;
  if (session_->generation() != generation_) restarted();
  if (const Stage now = session_->stage(); now != shown_stage_) {
    shown_stage_ = now;
    changes.stage = now;
  }
  const BalanceController& controller = session_->controller();
  const int window = std::max(1, controller.effective_window());
  const double eta = controller.effective_eta();
  if (window != window_ || eta != eta_) {
    changes.settings = window_ != 0;  // not at the first drain
    window_ = window;
    eta_ = eta;
    windowed_.reset(window, controller.config().spec.dt);
  }
  changes.window = window_;
  changes.eta = eta_;
  // Each sample's stage: in an experiment, the plan's at the sample's time (as robian run's
  // trace has it); outside one, what learning is doing.
  const bool experiment = shown_stage_ != Stage::kFree;
  const Stage outside = controller.learning() ? Stage::kLearn : Stage::kSteer;
  const StagePlan plan(config_);
  const double origin = session_->experiment_origin();
  samples_->drain([&](const StepSample& s) {
    const double windowed = windowed_.add(s.cost);
    const Stage stage = experiment ? plan.at(s.time - origin) : outside;
    if (record_) record_->write(s, 0.0, static_cast<int>(stage));
    sample(s, windowed, stage);
  });
  auto events = [&](const TaskEvent& e) {
    timing_.add(e);
    event(e);
  };
  p_events_->drain(events);
  l_events_->drain(events);
  learn_samples_->drain([&](const LearnSample& s) {
    if (learn) learn(s);
  });
  lost_ = samples_->lost() + learn_samples_->lost() + p_events_->lost() + l_events_->lost();
  return changes;
}

double WorkbenchModel::loop_rate(double wall_now_s) {
  const std::uint64_t propagations = session_->controller().counters().propagations.load();
  double rate = 0.0;
  if (last_rate_time_ > 0 && wall_now_s > last_rate_time_)
    rate = static_cast<double>(propagations - std::min(propagations, last_propagations_)) /
           (wall_now_s - last_rate_time_);
  last_propagations_ = propagations;
  last_rate_time_ = wall_now_s;
  return rate;
}

void WorkbenchModel::start_recording(const std::filesystem::path& path) {
  (void)stop_recording();
  record_ = std::make_unique<TraceWriter>(path);
}

std::string WorkbenchModel::stop_recording() {
  if (!record_) return {};
  std::string error;
  try {
    record_->finish();
  } catch (const std::runtime_error& e) {
    error = e.what();
  }
  record_.reset();
  return error;
}

bool WorkbenchModel::unsaved() const {
  return session_->controller().counters().applied.load() > applied_at_save_;
}

void WorkbenchModel::save_network(const std::filesystem::path& path) {
  NetworkDocument doc;
  doc.spec = session_->controller().config().spec;
  doc.parameters = session_->controller().parameters();
  app::stamp(doc, "robian-workbench", config().document, config().seed);
  doc.metadata["parameter_version"] = std::to_string(session_->controller().parameter_version());
  robian::save_network(path, doc);
  mark_saved();
}

void WorkbenchModel::load_network(const std::filesystem::path& path) {
  const NetworkDocument doc = robian::load_network(path);
  check_network_shape(doc, session_->controller().config().spec, path);
  session_->controller().replace_parameters(doc.parameters);
  mark_saved();
}

void WorkbenchModel::mark_saved() { applied_at_save_ = session_->controller().counters().applied.load(); }

}  // namespace robian
