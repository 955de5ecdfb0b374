// The main window's menus, File (experiments, runs, networks, reports, recording, exports) and
// Run, and the file actions they call.
#include <QCheckBox>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QKeySequence>
#include <QLabel>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>
#include <QSettings>
#include <QStatusBar>
#include <QTabWidget>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "app/workbench/control_panel.h"
#include "app/workbench/experiment_panel.h"
#include "app/workbench/export_dialog.h"
#include "app/workbench/learning_panel.h"
#include "app/workbench/main_window.h"
#include "app/workbench/scopes_panel.h"
#include "app/workbench/timing_panel.h"
#include "base/file_error.h"
#include "base/format.h"
#include "base/text_file.h"
#include "runtime/trace.h"
#include "widgets/learning_curve.h"
#include "widgets/network_view.h"
#include "widgets/plot_export.h"
#include "widgets/robot_view.h"
#include "widgets/scope.h"
#include "widgets/timing_lanes.h"

namespace robian {

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu("&File");
  file->addAction("&Open experiment...", this, [this] {
    const QString path =
        QFileDialog::getOpenFileName(this, "Open experiment", QString(), "Experiments (*.json)");
    if (path.isEmpty()) return;
    if (const QString error = openExperimentFrom(path); !error.isEmpty())
      QMessageBox::warning(this, "Open experiment", error);
  });
  file->addAction("Save experiment &as...", this, [this] {
    const QString path =
        QFileDialog::getSaveFileName(this, "Save experiment as", "experiment.json", "Experiments (*.json)");
    if (path.isEmpty()) return;
    if (const QString error = saveExperimentTo(path); !error.isEmpty())
      QMessageBox::warning(this, "Save experiment as", error);
  });
  file->addSeparator();
  file->addAction("Open &run...", this, [this] {
    const QString dir =
        QFileDialog::getExistingDirectory(this, "Open run (robian run --out, a sweep's runs/ID)");
    if (dir.isEmpty()) return;
    if (const QString error = openRunFrom(dir); !error.isEmpty())
      QMessageBox::warning(this, "Open run", error);
  });
  file->addAction("O&verlay a trace...", QKeySequence(Qt::CTRL | Qt::SHIFT | Qt::Key_V), this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, "Overlay a run's trace or a reference's",
                                                      overlayDir_, "Traces (*.csv *.csv.partial)");
    if (path.isEmpty()) return;
    if (const QString error = overlayFrom(path); !error.isEmpty())
      QMessageBox::warning(this, "Overlay", error);
  });
  file->addAction("Clear overlays", this, [this] { scopes_->clearOverlays(); });
  file->addSeparator();
  file->addAction("&Load network...", QKeySequence::Open, this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, "Load network", QString(), "Networks (*.json)");
    if (path.isEmpty()) return;
    if (const QString error = loadNetworkFrom(path); !error.isEmpty())
      QMessageBox::warning(this, "Load network", error);
  });
  file->addAction("&Save network...", QKeySequence::Save, this, [this] {
    const QString path =
        QFileDialog::getSaveFileName(this, "Save network", "network.json", "Networks (*.json)");
    if (path.isEmpty()) return;
    if (const QString error = saveNetworkTo(path); !error.isEmpty())
      QMessageBox::warning(this, "Save network", error);
  });
  file->addAction("Save &report...", this, [this] {
    if (!experiment_->hasReport()) {
      QMessageBox::information(this, "Save report", "No report yet: Run the experiment first.");
      return;
    }
    const QString path = QFileDialog::getSaveFileName(this, "Save report", "report.json", "Reports (*.json)");
    if (path.isEmpty()) return;
    if (const QString error = saveReportTo(path); !error.isEmpty())
      QMessageBox::warning(this, "Save report", error);
  });
  recentMenu_ = file->addMenu("Recent networks");
  updateRecentMenu();
  file->addSeparator();
  file->addAction("&Record to CSV...", this, [this] {
    if (recording()) {
      stopRecording();
      return;
    }
    const QString path = QFileDialog::getSaveFileName(this, "Record", "trace.csv", "CSV (*.csv)");
    if (path.isEmpty()) return;
    if (const QString error = startRecording(path); !error.isEmpty())
      QMessageBox::warning(this, "Record", error);
  });
  file->addAction("&Export plot...", QKeySequence(Qt::CTRL | Qt::Key_E), this, [this] {
    // The plot in view chosen first: the first on the page shown (the forces on a page with none).
    QString current = "forces";
    for (const auto& [name, widget] : plots())
      if (tabs_->currentWidget() == widget || tabs_->currentWidget()->isAncestorOf(widget)) {
        current = name;
        break;
      }
    ExportDialog dialog(plotNames(), current, this);
    if (dialog.exec() != QDialog::Accepted) return;
    if (const QString error = exportPlotTo(dialog.plot(), dialog.path(), dialog.size()); !error.isEmpty())
      QMessageBox::warning(this, "Export plot", error);
  });
  file->addSeparator();
  file->addAction("&Quit", QKeySequence::Quit, this, &QWidget::close);
  QMenu* run = menuBar()->addMenu("&Run");
  run->addAction("&Start", QKeySequence(Qt::Key_F5), this, &MainWindow::start);
  run->addAction("&Pause", QKeySequence(Qt::Key_F6), this, &MainWindow::pause);
  run->addAction("S&top", QKeySequence(Qt::Key_F7), this, &MainWindow::stop);
}

QString MainWindow::openExperimentFrom(const QString& path) {
  try {
    return applyExperiment(load_experiment(path.toStdString()));
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
}

QString MainWindow::saveExperimentTo(const QString& path) {
  try {
    write_text_file(path.toStdString(), editedExperiment().document.dump(2) + "\n");
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
  statusBar()->showMessage("saved " + path + " (robian run --config runs it)", 5000);
  return {};
}

QString MainWindow::saveReportTo(const QString& path) {
  const QString error = experiment_->saveTo(path);
  if (error.isEmpty()) statusBar()->showMessage("saved " + path, 4000);
  return error;
}

QString MainWindow::saveNetworkTo(const QString& path) {
  try {
    model_.save_network(path.toStdString());
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
  addRecent(path);
  statusBar()->showMessage("saved " + path, 4000);
  return {};
}

QString MainWindow::loadNetworkFrom(const QString& path) {
  try {
    model_.load_network(path.toStdString());
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
  network_->resetScales();
  addRecent(path);
  statusBar()->showMessage("loaded " + path + (controls_->learn()->isChecked() ? "" : " (frozen)"), 4000);
  return {};
}

QString MainWindow::startRecording(const QString& path) {
  try {
    model_.start_recording(path.toStdString());  // robian run's trace.csv columns
  } catch (const std::runtime_error& e) {
    recordLabel_->hide();
    return QString::fromUtf8(e.what());
  }
  recordLabel_->setText("REC " + QFileInfo(path).fileName());
  recordLabel_->show();
  return {};
}

void MainWindow::stopRecording() {
  if (const std::string error = model_.stop_recording(); !error.empty())
    statusBar()->showMessage(QString::fromStdString(error), 10000);
  if (recordLabel_) recordLabel_->hide();
}

void MainWindow::addRecent(const QString& path) {
  QSettings settings("ROBIAN", "Workbench");
  QStringList recent = settings.value("recentNetworks").toStringList();
  recent.removeAll(path);
  recent.prepend(path);
  while (recent.size() > 8) recent.removeLast();
  settings.setValue("recentNetworks", recent);
  updateRecentMenu();
}

void MainWindow::updateRecentMenu() {
  recentMenu_->clear();
  const QStringList recent = QSettings("ROBIAN", "Workbench").value("recentNetworks").toStringList();
  for (const QString& path : recent)
    recentMenu_->addAction(path, this, [this, path] {
      if (const QString error = loadNetworkFrom(path); !error.isEmpty())
        QMessageBox::warning(this, "Load network", error);
    });
  recentMenu_->setEnabled(!recent.isEmpty());
}

QString MainWindow::openRunFrom(const QString& where) {
  namespace fs = std::filesystem;
  if (experiment_->running()) return "the experiment is running: Stop ends it";
  const fs::path dir = where.toStdString();
  std::optional<nlohmann::json> report;
  std::optional<Trace> trace;
  std::vector<LearnSample> learning;
  try {  // everything read and checked before anything is shown
    if (!fs::is_directory(dir))
      throw FileError(dir, "not a run's directory (robian run --out DIR, or a sweep's runs/ID)");
    if (const fs::path file = dir / "report.json"; fs::exists(file)) {
      try {
        report = nlohmann::json::parse(read_text_file(file));
      } catch (const nlohmann::json::exception& e) {
        throw FileError(file, cat("not valid JSON (", e.what(), ")"));
      }
      if (!report->is_object() || report->value("format", "") != "robian-report")
        throw FileError(file, "not a report (its format is not \"robian-report\")");
    }
    fs::path trace_file = dir / "trace.csv";
    if (!fs::exists(trace_file)) trace_file = dir / "trace.csv.partial";  // an interrupted run's
    if (fs::exists(trace_file)) trace = read_trace(trace_file);
    fs::path learning_file = dir / "learning.csv";
    if (!fs::exists(learning_file)) learning_file = dir / "learning.csv.partial";
    if (fs::exists(learning_file)) learning = read_learning(learning_file);
    if (!report && !trace) throw FileError(dir, "holds neither report.json nor trace.csv");
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
  if (report)
    if (const QString error = experiment_->showReport(*report); !error.isEmpty())
      return QString::fromStdString((dir / "report.json").string()) + ": " + error;
  model_.session().pause();
  const bool traced = trace.has_value();
  if (traced) {
    // The windowed E as the run had it: its W_T and P, from its report, else the applied setup's.
    int window = model_.config().controller.learner.window;
    double dt = model_.config().schedule.propagation_period_s();
    if (report && report->contains("settings") && (*report)["settings"].is_object()) {
      const nlohmann::json& settings = (*report)["settings"];
      if (settings.contains("window") && settings["window"].is_number_integer() &&
          settings["window"].get<int>() > 0)
        window = settings["window"].get<int>();
      if (settings.contains("propagation_period_s") && settings["propagation_period_s"].is_number() &&
          settings["propagation_period_s"].get<double>() > 0)
        dt = settings["propagation_period_s"].get<double>();
    }
    overlayDir_ = QString::fromStdString(dir.string());  // its references' traces, if any, are there
    reviewed_ = std::move(trace);             // before review(): it shows the robot at the run's end
    learning_->review(*reviewed_, learning);  // before the scopes': their slider moves it too
    scopes_->review(*reviewed_,
                    QString::fromStdString(dir.filename().empty() ? dir.parent_path().filename().string()
                                                                  : dir.filename().string()),
                    window, dt);
    curve_->restart();
    std::optional<double> learn_start;
    for (const TraceRow& row : reviewed_->rows)
      if (row.stage == 1) {
        if (!learn_start) learn_start = row.sample.time;
        curve_->addSample(row.sample.time - *learn_start, row.sample.force);
      }
    tabs_->setCurrentIndex(0);
  }
  statusBar()->showMessage(
      "reviewing " + where + (report ? "" : " (no report)") + (traced ? "" : " (no trace)"), 8000);
  return {};
}

QString MainWindow::overlayFrom(const QString& where) {
  namespace fs = std::filesystem;
  if (scopes_->overlays() == ScopesPanel::kMaxOverlays)
    return QString("%1 overlays already: Clear overlays first").arg(ScopesPanel::kMaxOverlays);
  fs::path file = where.toStdString();
  Trace trace;
  try {
    if (fs::is_directory(file)) {  // a run's directory: its trace
      file = fs::exists(file / "trace.csv") ? file / "trace.csv" : file / "trace.csv.partial";
      if (!fs::exists(file)) throw FileError(where.toStdString(), "holds no trace.csv to overlay");
    }
    trace = read_trace(file);
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
  // A reference's trace is named for its controller; a run's for its directory.
  std::string name = file.stem().string();
  if (name.rfind("reference-", 0) == 0)
    name = name.substr(10);
  else if (name == "trace" || name == "trace.csv")
    name = file.parent_path().filename().string();
  scopes_->overlay(trace, QString::fromStdString(name));
  overlayDir_ = QString::fromStdString(file.parent_path().string());
  statusBar()->showMessage("overlaid " + QString::fromStdString(file.string()) + " as dashed curves", 6000);
  return {};
}

// What File > Export plot offers, in the tabs' order (the oscilloscopes' page first): one table,
// so that a name and its widget cannot part.
std::vector<std::pair<QString, QWidget*>> MainWindow::plots() const {
  std::vector<std::pair<QString, QWidget*>> out = {
      {"forces", scopes_->forces()}, {"outputs", scopes_->outputs()}, {"external", scopes_->external()},
      {"cost", scopes_->cost()},     {"moments", scopes_->moments()}, {"timing", timing_->lanes()},
      {"network", network_},         {"learning curve", curve_},      {"robot", robot_}};
  for (const auto& [name, scope] : learning_->plots()) out.emplace_back("learning: " + name, scope);
  return out;
}

QStringList MainWindow::plotNames() const {
  QStringList names;
  for (const auto& [name, widget] : plots()) names << name;
  return names;
}

QWidget* MainWindow::plot(const QString& name) const {
  for (const auto& [known, widget] : plots())
    if (known == name) return widget;
  return nullptr;
}

QString MainWindow::exportPlotTo(const QString& name, const QString& path, QSize size) {
  QWidget* widget = plot(name);
  if (widget == nullptr) return QString("%1: no such plot (%2)").arg(name, plotNames().join(", "));
  QString error;
  if (path.endsWith(".csv", Qt::CaseInsensitive)) {
    const auto* scope = qobject_cast<const Scope*>(widget);
    if (scope == nullptr)
      return QString("%1: only the scopes' time series write as CSV; export it as an image").arg(name);
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly | QIODevice::Text) || f.write(scope->visibleRangeCsv().toUtf8()) < 0 ||
        !f.flush())
      error = path + ": " + f.errorString();
  } else {
    error = exportPlot(widget, path, size);
  }
  if (error.isEmpty()) statusBar()->showMessage("exported " + name + " to " + path, 4000);
  return error;
}

}  // namespace robian
