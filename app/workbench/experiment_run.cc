#include "app/workbench/experiment_run.h"

namespace robian {

ExperimentRun::ExperimentRun(const ExperimentConfig& config, ExperimentOptions options) {
  options.stop = &stop_;
  options.progress = [this](const std::string& stage, double fraction) {
    std::lock_guard lock(mutex_);
    stage_ = stage;
    fraction_ = fraction;
  };
  // Called between periods on the run's own thread; the GUI thread takes the batch on its tick.
  options.on_sample = [this](const StepSample& s, double time, int stage) {
    std::lock_guard lock(mutex_);
    samples_.push_back({s, time, stage});
  };
  options.on_learn = [this](const LearnSample& s, double time) {
    std::lock_guard lock(mutex_);
    learn_samples_.emplace_back(s, time);
  };
  worker_ = std::thread([this, config, options = std::move(options)] {
    try {
      report_ = run_experiment(config, options);
    } catch (const ExperimentInterrupted&) {
      error_ = "stopped before the end: no report";
    } catch (const std::exception& e) {
      error_ = e.what();
    }
    finished_.store(true, std::memory_order_release);
  });
}

ExperimentRun::~ExperimentRun() {
  stop();
  worker_.join();
}

std::vector<ExperimentRun::Sample> ExperimentRun::take_samples() {
  std::vector<Sample> out;
  std::lock_guard lock(mutex_);
  out.swap(samples_);
  return out;
}

std::vector<std::pair<LearnSample, double>> ExperimentRun::take_learn_samples() {
  std::vector<std::pair<LearnSample, double>> out;
  std::lock_guard lock(mutex_);
  out.swap(learn_samples_);
  return out;
}

std::pair<std::string, double> ExperimentRun::progress() const {
  std::lock_guard lock(mutex_);
  return {stage_, fraction_};
}

}  // namespace robian
