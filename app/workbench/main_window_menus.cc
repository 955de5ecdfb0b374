// The main window's menus: File (experiments, networks, reports, recording, exports) and Run.
#include <QFile>
#include <QFileDialog>
#include <QKeySequence>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>

#include "app/workbench/experiment_panel.h"
#include "app/workbench/main_window.h"
#include "widgets/scope.h"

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
  file->addAction("&Export visible force range...", this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, "Export", "forces.csv", "CSV (*.csv)");
    if (path.isEmpty()) return;
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly | QIODevice::Text)) {
      QMessageBox::warning(this, "Export", path + ": " + f.errorString());
      return;
    }
    f.write(scopes_->forces()->visibleRangeCsv().toUtf8());
  });
  file->addAction("Save force plot as &PNG...", this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, "Save plot", "forces.png", "PNG (*.png)");
    if (!path.isEmpty() && !scopes_->forces()->savePng(path))
      QMessageBox::warning(this, "Save plot", path + ": cannot write");
  });
  file->addSeparator();
  file->addAction("&Quit", QKeySequence::Quit, this, &QWidget::close);
  QMenu* run = menuBar()->addMenu("&Run");
  run->addAction("&Start", QKeySequence(Qt::Key_F5), this, &MainWindow::start);
  run->addAction("&Pause", QKeySequence(Qt::Key_F6), this, &MainWindow::pause);
  run->addAction("S&top", QKeySequence(Qt::Key_F7), this, &MainWindow::stop);
}

}  // namespace robian
