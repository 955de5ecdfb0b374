// The main window's menus: File (experiments, networks, reports, recording, exports) and Run.
#include <QFile>
#include <QFileDialog>
#include <QKeySequence>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>
#include <QStatusBar>
#include <QTabWidget>

#include "app/workbench/experiment_panel.h"
#include "app/workbench/export_dialog.h"
#include "app/workbench/main_window.h"
#include "widgets/learning_curve.h"
#include "widgets/network_view.h"
#include "widgets/plot_export.h"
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
    // The plot in view, chosen first.
    const QString current =
        tabs_->currentIndex() == 0 ? "forces" : plotNames().value(tabs_->currentIndex() + 3);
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

// In the tabs' order, the oscilloscopes' page first: what File > Export plot offers.
QStringList MainWindow::plotNames() const {
  return {"forces", "outputs", "external", "cost", "moments", "timing", "network", "learning curve"};
}

QWidget* MainWindow::plot(const QString& name) const {
  const QStringList names = plotNames();
  QWidget* const plots[] = {scopes_->forces(),
                            scopes_->outputs(),
                            scopes_->external(),
                            scopes_->cost(),
                            scopes_->moments(),
                            timing_->lanes(),
                            network_,
                            curve_};
  const auto i = names.indexOf(name);
  return i < 0 ? nullptr : plots[i];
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
