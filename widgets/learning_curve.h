// The learning curve of an experiment's learning stage: the RMS force per window (10 s by
// default) on one axis, live, with the levels none, the reflex and the oracle reach on the same
// windows of the same schedule (runtime/references.h) drawn under it, so that someone
// tuning eta and W_T sees whether learning is approaching the reflex.
//
// The owner feeds the period-mean forces of the learning stage (addSample, times from the
// stage's start) and, when they are computed, the references' curves. The learned curve is the
// RMS of the 100 Hz period means; the references' of the 1 kHz sensor, which is at most a few
// per cent higher on these pushes (the period mean only smooths the sensor's noise).
#pragma once

#include <qwt_plot.h>
#include <QString>
#include <array>
#include <optional>
#include <vector>

#include "telemetry/reference_curves.h"

class QwtPlotCurve;

namespace robian {

class LearningCurve : public QwtPlot {
  Q_OBJECT

 public:
  explicit LearningCurve(QWidget* parent = nullptr);

  void setWindowSeconds(double seconds);
  // A new learning stage: the learned windows are cleared (the references stay).
  void restart();
  // One period-mean force sample at time t (s from the learning stage's start).
  void addSample(double t, const std::array<double, 3>& force);
  void setReferences(const ReferenceCurves& curves);
  void clearReferences();
  // 0, 1, 2: which axis is drawn.
  void setAxis(int axis);
  int axis() const { return axis_; }

  // The closed windows: end times, and RMS per axis.
  const std::vector<double>& windowEnds() const { return t_; }
  const std::array<std::vector<double>, 3>& windowRms() const { return rms_; }
  bool hasReferences() const { return references_.has_value(); }
  // The learned controller's reduction of the RMS force against none over the reflex's, pooled
  // over the newest `windows` closed windows both have whose no-control RMS is above
  // kQuietWindowN (a quiet window has nothing to reduce): the CLI's "learned / reflex reduction",
  // higher is better. NaN without references, without such windows, or where the reflex reduces
  // nothing there (or makes it worse).
  double fractionOfReflexReduction(int axis, int windows = 3) const;
  static constexpr double kQuietWindowN = 0.3;

 private:
  void closeWindow();
  void redraw();

  double window_s_ = 10.0, next_end_;
  std::array<double, 3> sum_sq_{};
  long count_ = 0;
  std::vector<double> t_;
  std::array<std::vector<double>, 3> rms_;
  std::optional<ReferenceCurves> references_;
  int axis_ = 0;
  QwtPlotCurve *learned_ = nullptr, *none_ = nullptr, *reflex_ = nullptr, *oracle_ = nullptr;
};

}  // namespace robian
