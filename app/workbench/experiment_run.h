// The experiment of `robian run` in the workbench: run_experiment on a worker thread, with the
// same stage plan, torso, schedules and references as the command line (so the same file and seed
// give the same report in lockstep, bit for bit), its step samples and progress handed to the GUI
// thread, which polls; stop() ends it at its next observation.
#pragma once

#include <atomic>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "runtime/experiment.h"

namespace robian {

class ExperimentRun {
 public:
  struct Sample {
    StepSample sample;
    double time;  // the experiment's time (trace.csv's)
    int stage;    // 0 stand, 1 learning, 2 steering (trace.csv's)
  };

  // Starts at once. `options` as for run_experiment; its progress, on_sample and stop are this
  // run's own.
  ExperimentRun(const ExperimentConfig& config, ExperimentOptions options);
  ~ExperimentRun();  // stops and joins
  ExperimentRun(const ExperimentRun&) = delete;
  ExperimentRun& operator=(const ExperimentRun&) = delete;

  void stop() { stop_.store(true); }
  bool finished() const { return finished_.load(std::memory_order_acquire); }
  // The samples that came since the last call, in order.
  std::vector<Sample> take_samples();
  // The learning iterations' records likewise, each with its experiment time.
  std::vector<std::pair<LearnSample, double>> take_learn_samples();
  // The stage the run is in ("stand", "learn", "steer", ...) and its completed fraction.
  std::pair<std::string, double> progress() const;
  // Once finished: the report, or why there is none (interrupted, an error).
  const std::optional<ExperimentReport>& report() const { return report_; }
  const std::string& error() const { return error_; }

 private:
  std::atomic<bool> stop_{false}, finished_{false};
  mutable std::mutex mutex_;  // samples_ and the progress
  std::vector<Sample> samples_;
  std::vector<std::pair<LearnSample, double>> learn_samples_;
  std::string stage_;
  double fraction_ = 0.0;
  std::optional<ExperimentReport> report_;  // written by the worker before finished_
  std::string error_;
  std::thread worker_;
};

}  // namespace robian
