// The workbench without its widgets: the engine session it drives, the telemetry it follows,
// the experiment's stage as the window last showed it, the windowed cost, the recording, and
// whether the trained network is saved. MainWindow draws it and its panels; tests may drive it
// headless. No Qt here: it runs on the GUI thread, as a plain object of the engine's API.
#pragma once

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "runtime/session.h"
#include "runtime/stages.h"
#include "runtime/trace.h"

namespace robian {

// E (eq. 1) summed over the last W_T step samples, times dt: the cost scope's windowed channel.
class WindowedCost {
 public:
  void reset(int window, double dt) {
    ring_.assign(static_cast<std::size_t>(std::max(1, window)), 0.0);
    next_ = 0, sum_ = 0.0, dt_ = dt;
  }
  // Adds a step's cost; the window's E after it.
  double add(double cost) {
    if (ring_.empty()) reset(1, dt_);
    sum_ += cost - ring_[next_];
    ring_[next_] = cost;
    next_ = (next_ + 1) % ring_.size();
    return dt_ * sum_;
  }

 private:
  std::vector<double> ring_;
  std::size_t next_ = 0;
  double sum_ = 0.0, dt_ = 0.0;
};

class WorkbenchModel {
 public:
  explicit WorkbenchModel(const ExperimentConfig& config);
  ~WorkbenchModel();  // closes the recording, pauses the engine

  EngineSession& session() { return *session_; }
  const EngineSession& session() const { return *session_; }
  const ExperimentConfig& config() const { return config_; }

  // A new session for a new experiment (Apply): the old one goes, the streams are followed
  // anew, the network counts as saved.
  void replace(std::unique_ptr<EngineSession> next, const ExperimentConfig& config);
  // The session started over (stop()): its streams read from now on, the counters from zero.
  void restarted();

  // What a drain saw change: the stage the engine switched to, the learner settings it took.
  struct Changes {
    std::optional<Stage> stage;
    bool settings = false;  // W_T or eta now in effect differ from the last drain's
    int window = 0;
    double eta = 0.0;
  };
  using SampleSink = std::function<void(const StepSample&, double windowed_cost, Stage stage)>;
  using EventSink = std::function<void(const TaskEvent&)>;
  using LearnSink = std::function<void(const LearnSample&)>;
  // Drains the telemetry: every step sample, with the windowed cost E (eq. 1 summed over the
  // last W_T steps, times dt) and its stage, to `sample`, and to the recording; every task event to `event`
  // and the timing summary; every learning iteration's record to `learn`. Reads from now on by itself
  // when the session started over.
  Changes drain(const SampleSink& sample, const EventSink& event, const LearnSink& learn = {});

  // The stage the window shows: the engine's, as of the last drain.
  Stage shown_stage() const { return shown_stage_; }
  // A time of the plant as a time of the experiment (its stages' clock).
  double experiment_time(double plant_t) const { return plant_t - session_->experiment_origin(); }
  const TimingSummary& timing() const { return timing_; }
  std::uint64_t lost_telemetry() const { return lost_; }
  // Propagations per second since the last call (0 at the first).
  double loop_rate(double wall_now_s);

  // The trace columns of robian run's trace.csv. Throws std::runtime_error naming the file.
  void start_recording(const std::filesystem::path& path);
  // Closes the recording; returns what was wrong with it ("" when it is whole).
  std::string stop_recording();
  bool recording() const { return record_ != nullptr; }
  // A recording a row of which could not be written (a full disk): nothing more goes to it.
  bool recording_failed() const { return record_ && !record_->error().empty(); }

  // The controller's network to a file (docs/network-format.md), and a file's network into the
  // running controller, checked whole first (its values, and its shape against the
  // experiment's): on an error nothing changes. Either counts as saved. Throw FileError or
  // std::invalid_argument naming the file.
  void save_network(const std::filesystem::path& path);
  void load_network(const std::filesystem::path& path);

  // The network learned since the last save or load.
  bool unsaved() const;
  void mark_saved();

 private:
  void attach(bool from_now);
  void forget_counts();  // what was counted of the run before: the network counts as saved

  ExperimentConfig config_;
  std::unique_ptr<EngineSession> session_;
  std::uint64_t generation_ = 0;
  std::unique_ptr<RecordStream<StepSample>::Reader> samples_;
  std::unique_ptr<RecordStream<LearnSample>::Reader> learn_samples_;
  std::unique_ptr<RecordStream<TaskEvent>::Reader> p_events_, l_events_;
  TimingSummary timing_;
  std::uint64_t lost_ = 0;
  Stage shown_stage_ = Stage::kFree;
  WindowedCost windowed_;  // over the W_T in effect
  int window_ = 0;
  double eta_ = 0.0;
  std::unique_ptr<TraceWriter> record_;
  std::uint64_t applied_at_save_ = 0;
  std::uint64_t last_propagations_ = 0;
  double last_rate_time_ = 0.0;
};

}  // namespace robian
