#include "app/workbench/scopes_panel.h"

#include <QColor>
#include <QGridLayout>

#include "widgets/scope.h"

namespace robian {
namespace {
const QColor kAxisColor[3] = {QColor(255, 90, 80), QColor(120, 200, 255), QColor(120, 240, 120)};
const char* kAxisName[3] = {"X", "Y", "Z"};
}  // namespace

ScopesPanel::ScopesPanel(QWidget* parent) : QWidget(parent) {
  auto* grid = new QGridLayout(this);
  forces_ = new Scope("Forces at the sensor (F_Y less the weight)", "N");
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
  grid->addWidget(forces_, 0, 0);
  grid->addWidget(outputs_, 0, 1);
  grid->addWidget(external_, 1, 0);
  grid->addWidget(cost_, 1, 1);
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
