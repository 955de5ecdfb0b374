#include "app/workbench/scopes_panel.h"

#include <QColor>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSignalBlocker>
#include <QSlider>

#include "app/workbench/workbench_model.h"
#include "widgets/scope.h"

namespace robian {
namespace {
const QColor kAxisColor[3] = {QColor(255, 90, 80), QColor(120, 200, 255), QColor(120, 240, 120)};
const char* kAxisName[3] = {"X", "Y", "Z"};
}  // namespace

ScopesPanel::ScopesPanel(QWidget* parent) : QWidget(parent) {
  auto* grid = new QGridLayout(this);
  forces_ = new Scope("Forces at the sensor, less the trunk's weight", "N");
  moments_ = new Scope("Moments at O0", "N m");
  outputs_ = new Scope("Targets (network outputs) and measured positions", "m");
  cost_ = new Scope("Instantaneous cost (eq. 1, scaled forces)", "");
  external_ = new Scope("External forces on the trunk", "N");
  for (int a = 0; a < 3; ++a) {
    forces_->addChannel(QString("F_%1").arg(kAxisName[a]), kAxisColor[a]);
    moments_->addChannel(QString("M_%1").arg(kAxisName[a]), kAxisColor[a]);
    external_->addChannel(QString("push %1").arg(kAxisName[a]), kAxisColor[a]);
  }
  for (int a = 0; a < 3; ++a) {
    outputs_->addChannel(QString("target %1").arg(kAxisName[a]), kAxisColor[a]);
    outputs_->addChannel(QString("position %1").arg(kAxisName[a]), kAxisColor[a].darker(170));
  }
  cost_->addChannel("cost", QColor(255, 220, 90));
  cost_->addChannel("windowed E (x 100)", QColor(255, 120, 255));
  reviewBar_ = new QWidget;
  auto* bar = new QHBoxLayout(reviewBar_);
  bar->setContentsMargins(0, 0, 0, 0);
  reviewName_ = new QLabel;
  slider_ = new QSlider(Qt::Horizontal);
  slider_->setRange(0, 1000);
  slider_->setToolTip("The reviewed run's time: the scopes' window ends here");
  auto* live = new QPushButton("Back to live");
  bar->addWidget(reviewName_);
  bar->addWidget(slider_, 1);
  bar->addWidget(live);
  reviewBar_->hide();
  connect(slider_, &QSlider::valueChanged, this, &ScopesPanel::showReviewedUntil);
  connect(live, &QPushButton::clicked, this, &ScopesPanel::endReview);
  grid->addWidget(reviewBar_, 0, 0, 1, 2);
  grid->addWidget(forces_, 1, 0);
  grid->addWidget(outputs_, 1, 1);
  grid->addWidget(external_, 2, 0);
  grid->addWidget(cost_, 2, 1);
}

void ScopesPanel::markStage(double t, int stage) {
  static const char* kStageName[3] = {"stand", "learning", "steering, frozen"};
  if (stage >= 0 && stage < 3) mark(t, kStageName[stage]);
}

void ScopesPanel::review(const Trace& trace, const QString& name, int window_steps, double dt) {
  const int rows = static_cast<int>(trace.rows.size());
  for (Scope* scope : all()) scope->setCapacity(std::max(Scope::kCapacity, rows));  // every step, and clear
  WindowedCost windowed;
  windowed.reset(window_steps, dt);
  int stage = -1;
  for (const TraceRow& row : trace.rows) {
    if (row.stage != stage) markStage(row.sample.time, stage = row.stage);
    append(row.sample, windowed.add(row.sample.cost));
  }
  reviewStart_ = rows ? trace.rows.front().sample.time : 0.0;
  reviewEnd_ = rows ? trace.rows.back().sample.time : 0.0;
  reviewName_->setText(
      QString("<b>reviewing</b> %1 (%2 s%3)")
          .arg(name)
          .arg(reviewEnd_ - reviewStart_, 0, 'f', 1)
          .arg(trace.ends.empty() ? QString() : ", partial: " + QString::fromStdString(trace.ends)));
  reviewBar_->show();
  {
    const QSignalBlocker quiet(slider_);  // shown once, below, whether the value changes or not
    slider_->setValue(slider_->maximum());
  }
  showReviewedUntil(slider_->maximum());  // the run's end first, as at the end of a run here
}

bool ScopesPanel::reviewing() const { return !reviewBar_->isHidden(); }

void ScopesPanel::showReviewedUntil(int value) {
  if (reviewBar_->isHidden()) return;
  const double window = forces_->windowSeconds();
  const double first = reviewStart_ + window, last = std::max(first, reviewEnd_);
  const double t1 = first + (last - first) * value / slider_->maximum();
  for (Scope* scope : all()) scope->showUntil(t1);
  emit reviewedUntil(t1);
}

void ScopesPanel::endReview() {
  if (reviewBar_->isHidden()) return;
  reviewBar_->hide();
  for (Scope* scope : all()) scope->setCapacity(Scope::kCapacity);
  emit reviewEnded();
}

void ScopesPanel::append(const StepSample& s, double windowed_cost) {
  for (int a = 0; a < 3; ++a) {
    forces_->append(a, s.time, s.force[a]);
    moments_->append(a, s.time, s.moment[a]);
    external_->append(a, s.time, s.external[a]);
    outputs_->append(2 * a, s.time, s.target[a]);
    outputs_->append(2 * a + 1, s.time, s.position[a]);
  }
  cost_->append(0, s.time, s.cost);
  cost_->append(1, s.time, 100.0 * windowed_cost);
}

bool ScopesPanel::overlay(const Trace& trace, const QString& name) {
  if (overlays_ == kMaxOverlays) return false;
  static const Qt::PenStyle kStyle[kMaxOverlays] = {Qt::DashLine, Qt::DotLine, Qt::DashDotLine};
  const Qt::PenStyle style = kStyle[overlays_++];
  const int n = static_cast<int>(trace.rows.size());
  QVector<double> t(n);
  for (int i = 0; i < n; ++i) t[i] = trace.rows[i].sample.time;
  auto series = [&](auto value) {
    QVector<double> v(n);
    for (int i = 0; i < n; ++i) v[i] = value(trace.rows[i].sample);
    return v;
  };
  for (int a = 0; a < 3; ++a) {
    const QColor light = kAxisColor[a].lighter(150);
    forces_->addOverlay(QString("%1 F_%2").arg(name, kAxisName[a]), light, t,
                        series([a](const StepSample& s) { return s.force[a]; }), style);
    moments_->addOverlay(QString("%1 M_%2").arg(name, kAxisName[a]), light, t,
                         series([a](const StepSample& s) { return s.moment[a]; }), style);
    outputs_->addOverlay(QString("%1 target %2").arg(name, kAxisName[a]), light, t,
                         series([a](const StepSample& s) { return s.target[a]; }), style);
  }
  cost_->addOverlay(QString("%1 cost").arg(name), QColor(255, 220, 90).lighter(130), t,
                    series([](const StepSample& s) { return s.cost; }), style);
  return true;
}

void ScopesPanel::clearOverlays() {
  for (Scope* scope : all()) scope->clearOverlays();
  overlays_ = 0;
}

void ScopesPanel::refresh() {
  for (Scope* scope : all()) scope->refresh();
}

void ScopesPanel::clear() {
  for (Scope* scope : all()) scope->clear();
}

void ScopesPanel::mark(double t, const QString& text) {
  for (Scope* scope : {forces_, outputs_, cost_}) scope->addMarker(t, text);
}

void ScopesPanel::setWindowSeconds(double seconds) {
  for (Scope* scope : all()) scope->setWindowSeconds(seconds);
}

void ScopesPanel::togglePause() {
  const bool pause = !forces_->paused();
  for (Scope* scope : all()) scope->setPaused(pause);
}

}  // namespace robian
