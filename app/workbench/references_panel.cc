#include "app/workbench/references_panel.h"

#include <QLabel>
#include <QPushButton>
#include <QTimer>
#include <QVBoxLayout>
#include <chrono>

namespace robian {
namespace {

// The table's frame: a header, the three references' rows and a line under them, whether the rows
// hold figures or dashes, so that the panel keeps its height (and the panels under it their
// place) when the references come.
QString table_html(const QString& rows, const QString& line) {
  return "<table cellspacing=4><tr><th></th><th>RMS X</th><th>Y</th><th>Z (N)</th><th>removed "
         "X</th><th>Z</th></tr>" +
         rows + "</table>" + (line.isEmpty() ? QString("&nbsp;") : line);
}

QString empty_rows() {
  QString rows;
  for (const char* name : {"none", "reflex", "oracle"})
    rows +=
        QString("<tr><td>%1</td><td>-.---</td><td>-.---</td><td>-.---</td><td>--.-</td><td>--.-</td></tr>")
            .arg(name);  // (figures' widths)
  return rows;
}

}  // namespace

ReferencesPanel::ReferencesPanel(const ExperimentConfig& config, QWidget* parent)
    : QGroupBox("References (steering schedule)", parent), config_(config) {
  auto* layout = new QVBoxLayout(this);
  auto* button = new QPushButton("Compute none, reflex, oracle");
  button->setToolTip(
      "What robian run compares the learned controller with, on this experiment's steering schedule: the "
      "masses "
      "held, the reflex (the best causal filter of its class, fitted on the learning pushes) and the oracle "
      "(knows the pushes in advance). About a second of both cores.");
  connect(button, &QPushButton::clicked, this, &ReferencesPanel::compute);
  layout->addWidget(button);
  table_ = new QLabel(table_html(empty_rows(), "not computed"));
  table_->setTextFormat(Qt::RichText);
  layout->addWidget(table_);
  timer_ = new QTimer(this);
  timer_->setInterval(100);
  connect(timer_, &QTimer::timeout, this, &ReferencesPanel::poll);
}

ReferencesPanel::~ReferencesPanel() {
  if (job_.valid()) job_.wait();  // the worker reads nothing of ours, but let it finish
}

void ReferencesPanel::setExperiment(const ExperimentConfig& config, bool pushes_ours) {
  config_ = config;
  pushes_ours_ = pushes_ours;
  stale_ = job_.valid();  // a job under way computes the previous experiment
  if (!stale_) table_->setText(table_html(empty_rows(), "not computed (the setup changed)"));
}

void ReferencesPanel::compute() {
  if (job_.valid()) return;  // one at a time
  if (!pushes_ours_) {
    table_->setText(table_html(empty_rows(), "none over the link: the pushes are people's"));
    return;
  }
  table_->setText(table_html(empty_rows(), "computing ..."));
  stale_ = false;
  job_ = std::async(std::launch::async, [config = config_] { return run_references(config); });
  timer_->start();
}

void ReferencesPanel::poll() {
  if (!job_.valid() || job_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  timer_->stop();
  try {
    const References r = job_.get();
    QString html;
    auto row = [&](const QString& name, const ForceFigures& f) {
      html += QString("<tr><td>%1</td><td>%2</td><td>%3</td><td>%4</td><td>%5 %</td><td>%6 %</td></tr>")
                  .arg(name)
                  .arg(f.rms[0], 0, 'f', 3)
                  .arg(f.rms[1], 0, 'f', 3)
                  .arg(f.rms[2], 0, 'f', 3)
                  .arg(reduction_pct(r.none.rms[0], f.rms[0]), 0, 'f', 1)
                  .arg(reduction_pct(r.none.rms[2], f.rms[2]), 0, 'f', 1);
    };
    row("none", r.none);
    row(r.reflex_design.certified() ? "reflex" : "reflex (not certified)", r.reflex);
    row(r.oracle_certified ? "oracle" : "oracle (not certified)", r.oracle);
    table_->setText(table_html(html, stale_ ? "for the previous setup: compute again" : ""));
    if (!stale_) emit computed(r);
  } catch (const std::exception& e) {
    table_->setText(table_html(empty_rows(), QString("failed: %1").arg(QString::fromUtf8(e.what()))));
  }
}

}  // namespace robian
