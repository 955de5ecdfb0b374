// The workbench's oscilloscopes (§5.1, Fig. 9): forces at the sensor, targets and positions,
// the external forces, the cost and the windowed E on one page, and the moments on another;
// fed with the engine's step samples, redrawn on the display tick.
#pragma once

#include <QString>
#include <QWidget>
#include <array>

#include "engine/telemetry/telemetry.h"

namespace robian {

class Scope;

class ScopesPanel : public QWidget {
  Q_OBJECT

 public:
  explicit ScopesPanel(QWidget* parent = nullptr);

  // The moments' scope, shown on a page of its own (the owner adds it to its tabs).
  Scope* moments() const { return moments_; }
  Scope* forces() const { return forces_; }
  Scope* outputs() const { return outputs_; }
  Scope* cost() const { return cost_; }
  Scope* external() const { return external_; }

  // One step sample, and the windowed E at it (plotted x 100).
  void append(const StepSample& s, double windowed_cost);
  void refresh();
  void clear();
  // A labelled line at time t on the forces, the outputs and the cost (a stage, a setting).
  void mark(double t, const QString& text);
  void setWindowSeconds(double seconds);
  // Pauses every scope, or resumes them all when the forces' scope is paused.
  void togglePause();

 private:
  std::array<Scope*, 5> all() const { return {forces_, moments_, outputs_, cost_, external_}; }

  Scope *forces_ = nullptr, *moments_ = nullptr, *outputs_ = nullptr, *cost_ = nullptr, *external_ = nullptr;
};

}  // namespace robian
