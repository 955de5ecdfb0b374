// The workbench's oscilloscopes (§5.1, Fig. 9): forces at the sensor, targets and positions,
// the external forces, the cost and the windowed E on one page, and the moments on another;
// fed with the engine's step samples, redrawn on the display tick.
#pragma once

#include <QString>
#include <QWidget>
#include <array>

#include "runtime/trace.h"
#include "telemetry/telemetry.h"

class QLabel;
class QSlider;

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
  // The line of a stage's start (the trace's stage number: 0 stand, 1 learning, 2 steering).
  void markStage(double t, int stage);

  // A run reviewed (File > Open run): its trace in the scopes, whole, with a time slider over it
  // and a bar naming it; the live session's samples are not shown meanwhile. `window_steps` and
  // `dt` make the windowed E as the run had it.
  void review(const Trace& trace, const QString& name, int window_steps, double dt);
  bool reviewing() const;
  // Back to the live session: the scopes empty, following the newest sample again.
  void endReview();
  QSlider* reviewSlider() const { return slider_; }

  // Another run's or a reference's trace (robian run --reference-traces) over the scopes as dashed
  // curves, on its own times: its forces, targets, moments and cost (its pushes are the run's on
  // the same schedule, and would only crowd the legend), each named
  // "NAME F_X" and so on. Up to kMaxOverlays, each with its own dash pattern; false beyond.
  static constexpr int kMaxOverlays = 3;
  bool overlay(const Trace& trace, const QString& name);
  void clearOverlays();
  int overlays() const { return overlays_; }

  void setWindowSeconds(double seconds);
  // Pauses every scope, or resumes them all when the forces' scope is paused.
  void togglePause();

 signals:
  void reviewEnded();
  // The reviewed window now ends at t1 (the slider moved, or a run was opened).
  void reviewedUntil(double t1);

 private:
  std::array<Scope*, 5> all() const { return {forces_, moments_, outputs_, cost_, external_}; }
  void showReviewedUntil(int slider_value);

  Scope *forces_ = nullptr, *moments_ = nullptr, *outputs_ = nullptr, *cost_ = nullptr, *external_ = nullptr;
  QWidget* reviewBar_ = nullptr;
  QLabel* reviewName_ = nullptr;
  QSlider* slider_ = nullptr;
  double reviewStart_ = 0.0, reviewEnd_ = 0.0;  // the reviewed trace's first and last times
  int overlays_ = 0;
};

}  // namespace robian
