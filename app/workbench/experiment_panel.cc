#include "app/workbench/experiment_panel.h"

#include <QHeaderView>
#include <QLabel>
#include <QTableWidget>
#include <QTimer>
#include <QVBoxLayout>

#include "app/support/provenance.h"
#include "app/workbench/learning_panel.h"
#include "app/workbench/scopes_panel.h"
#include "runtime/stages.h"
#include "widgets/learning_curve.h"
#include "widgets/robot_view.h"

#include <cmath>

#include "base/text_file.h"
#include "runtime/experiment.h"

namespace robian {

ExperimentPanel::ExperimentPanel(ScopesPanel* scopes, LearningCurve* curve, RobotView* robot,
                                 LearningPanel* learning, QWidget* parent)
    : QWidget(parent), scopes_(scopes), curve_(curve), robot_(robot), learning_(learning) {
  auto* layout = new QVBoxLayout(this);
  table_ = new QTableWidget(0, 6);
  table_->setHorizontalHeaderLabels({"RMS X (N)", "RMS Y (N)", "RMS Z (N)", "reduction X", "Y", "Z"});
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  table_->verticalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  layout->addWidget(table_, 1);
  notes_ = new QLabel;
  notes_->setWordWrap(true);
  notes_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  layout->addWidget(notes_);
  showMessage(
      "No experiment run yet: Run the experiment (the Run box) runs robian run's on the applied setup, "
      "and its result shows here.");
  timer_ = new QTimer(this);
  timer_->setInterval(50);
  connect(timer_, &QTimer::timeout, this, &ExperimentPanel::poll);
}

ExperimentPanel::~ExperimentPanel() = default;  // the run stops and joins

void ExperimentPanel::run(const ExperimentConfig& config, const ExperimentOptions& options) {
  run_.reset();
  scopes_->clear();
  learning_->clear();
  curve_->restart();
  curve_->setWindowSeconds(config.learning_curve_window_s);
  learn_start_ = StagePlan(config).start(Stage::kLearn);
  last_stage_ = -1;
  windowed_.reset(config.controller.learner.window, config.schedule.propagation_period_s());
  showMessage("running ...");
  run_ = std::make_unique<ExperimentRun>(config, options);
  timer_->start();
}

void ExperimentPanel::stop() {
  if (!run_) return;
  run_->stop();
  showMessage(
      "stopping: the run ends at its next observation, once the references computed beside it are done");
}

QString ExperimentPanel::progressText() const {
  if (!run_) return {};
  const auto [stage, fraction] = run_->progress();
  return stage.empty()
             ? QString("starting")
             : QString("%1 %2 %").arg(QString::fromStdString(stage)).arg(std::lround(100 * fraction));
}

// The samples so far into the scopes (the learning stage's into the learning curve too, from its
// start), a marker where a stage begins; at the end, the report or why there is none.
void ExperimentPanel::poll() {
  if (!run_) return;
  const bool done = run_->finished();  // (before the last samples: none come after it)
  std::optional<StepSample> newest;
  for (const ExperimentRun::Sample& s : run_->take_samples()) {
    StepSample shown = s.sample;
    shown.time = s.time;
    if (s.stage != last_stage_) {
      scopes_->markStage(s.time, s.stage);
      last_stage_ = s.stage;
    }
    if (s.stage == 1) curve_->addSample(s.time - learn_start_, s.sample.force);
    scopes_->append(shown, windowed_.add(s.sample.cost));
    learning_->appendStep(s.sample, s.time);
    newest = shown;
  }
  for (const auto& [s, time] : run_->take_learn_samples()) learning_->appendLearn(s, time);
  scopes_->refresh();
  if (learning_->isVisible()) learning_->refresh();
  if (newest) robot_->showSample(*newest);
  if (!done) return;
  timer_->stop();
  const bool ok = run_->report().has_value();
  if (ok) {
    nlohmann::json j = run_->report()->to_json();
    j.update(app::created("robian-workbench"));
    if (const QString error = showReport(j); !error.isEmpty()) showMessage(error);
  } else {
    showMessage(QString::fromStdString(run_->error()));
  }
  run_.reset();
  emit finished(ok);
}

void ExperimentPanel::showMessage(const QString& text) {
  report_.reset();
  table_->setRowCount(0);
  notes_->setText(text);
}

QString ExperimentPanel::showReport(const nlohmann::json& j) {
  // Everything read first (at(): a reviewed report may lack a field), then shown.
  std::vector<SummaryRow> rows;
  QString notes;
  try {
    rows = summary_rows(j);
    notes = QString("Steering stage, %1 s, seed %2, %3.")
                .arg(j.at("settings").at("steer_s").get<double>())
                .arg(j.at("seed").get<unsigned long long>())
                .arg(QString::fromStdString(j.at("scheduler").get<std::string>()));
    if (rows.empty()) notes += " No references.";
    if (j.contains("fraction_of_reflex_reduction") && j.at("fraction_of_reflex_reduction").is_object()) {
      const auto& fr = j.at("fraction_of_reflex_reduction");
      auto ratio = [&fr](const char* axis) {
        const auto& v = fr.at(axis);
        return v.is_null() ? QString("-") : QString::number(v.get<double>(), 'f', 2);
      };
      notes +=
          QString(" Learned / reflex reduction: X %1, Y %2, Z %3.").arg(ratio("x"), ratio("y"), ratio("z"));
    }
    for (const char* list : {"reference_warnings", "warnings"})
      if (j.contains(list))
        for (const auto& w : j.at(list))
          notes +=
              QString("<br>%1: %2")
                  .arg(list[0] == 'r' ? "note" : "warning", QString::fromStdString(w.get<std::string>()));
    const auto& speed = j.at("speed");
    notes += QString("<br>%1 s simulated in %2 s (%3x real time). File &gt; Save report writes report.json.")
                 .arg(speed.at("simulated_s").get<double>(), 0, 'f', 0)
                 .arg(speed.at("wall_s").get<double>(), 0, 'f', 1)
                 .arg(speed.at("times_realtime").get<double>(), 0, 'f', 0);
  } catch (const nlohmann::json::exception& e) {
    return QString("not a report this build reads (%1)").arg(QString::fromUtf8(e.what()));
  }
  report_ = j;
  table_->setRowCount(static_cast<int>(rows.size()));
  QStringList names;
  for (int r = 0; r < static_cast<int>(rows.size()); ++r) {
    const SummaryRow& row = rows[static_cast<std::size_t>(r)];
    names << QString::fromStdString(row.name);
    for (int a = 0; a < 3; ++a) {
      table_->setItem(r, a, new QTableWidgetItem(QString::number(row.rms[a], 'f', 3)));
      table_->setItem(
          r, 3 + a,
          new QTableWidgetItem(row.reduction_pct ? QString("%1 %").arg((*row.reduction_pct)[a], 0, 'f', 1)
                                                 : QString("-")));
    }
  }
  table_->setVerticalHeaderLabels(names);
  notes_->setText(notes);
  return {};
}

QString ExperimentPanel::saveTo(const QString& path) const {
  if (!report_) return "no report to save: run the experiment first";
  try {
    write_text_file(path.toStdString(), report_->dump(2) + "\n");
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
  return {};
}

}  // namespace robian
