// The experiment of `robian run` in the workbench, and its result. run() starts run_experiment
// on a worker thread (ExperimentRun): the same stage plan, fresh torso, steering schedule and
// references as the command line, so the same file and seed give the same report in lockstep,
// bit for bit. While it runs, its step samples go to the oscilloscopes and the learning curve
// (polled on a timer of its own); at the end the panel shows the summary table `robian run`
// prints (summary_rows: none, the learned controller and the references on the steering stage,
// RMS force and reduction against none), the fraction of the reflex's reduction, the warnings and
// the speed; saveTo() writes the report as the command line writes report.json.
#pragma once

#include <QString>
#include <QWidget>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "app/workbench/experiment_run.h"
#include "app/workbench/workbench_model.h"

class QLabel;
class QTableWidget;
class QTimer;

namespace robian {

class LearningCurve;
class LearningPanel;
class RobotView;
class ScopesPanel;

class ExperimentPanel : public QWidget {
  Q_OBJECT

 public:
  ExperimentPanel(ScopesPanel* scopes, LearningCurve* curve, RobotView* robot, LearningPanel* learning,
                  QWidget* parent = nullptr);
  ~ExperimentPanel() override;

  // Starts the experiment (stopping one under way first); the scopes and the learning curve
  // start over with it.
  void run(const ExperimentConfig& config, const ExperimentOptions& options);
  void stop();
  bool running() const { return run_ != nullptr; }
  // "learn 42 %", or empty when nothing runs.
  QString progressText() const;

  bool hasReport() const { return report_.has_value(); }
  const std::optional<nlohmann::json>& report() const { return report_; }
  // Writes the report as `robian run` writes report.json; an empty string, or the error.
  QString saveTo(const QString& path) const;

  // A report's table and notes, as at the end of a run here (File > Open run's): an empty
  // string, or why it cannot be shown (a field missing), with nothing changed.
  QString showReport(const nlohmann::json& report);

  QTableWidget* table() const { return table_; }
  QLabel* notes() const { return notes_; }

 signals:
  // The run ended: with a report (ok), or stopped or failed (the panel says why).
  void finished(bool ok);

 private:
  void poll();
  void showMessage(const QString& text);

  ScopesPanel* scopes_;
  LearningCurve* curve_;
  RobotView* robot_;
  LearningPanel* learning_;
  QTableWidget* table_ = nullptr;
  QLabel* notes_ = nullptr;
  QTimer* timer_ = nullptr;
  std::unique_ptr<ExperimentRun> run_;
  double learn_start_ = 0.0;
  int last_stage_ = -1;
  WindowedCost windowed_;
  std::optional<nlohmann::json> report_;
};

}  // namespace robian
