// The network at a glance: the weights w_ij as a heat map (row i = from, column j = to; blue
// negative, red positive), then the biases and the time constants as two more columns (time
// constants on a log scale from dt to their maximum). Updated live by its owner with
// setParameters(). The weights' and biases' colour scales are held, not refitted at every
// refresh (a uniform change would not show): each is the 1-2-5 value at or above the largest
// magnitude seen since resetScales(), stepping up only when a value goes beyond it. A cell's
// value shows in a tooltip under the pointer.
#pragma once

#include <QWidget>

#include "engine/ctrnn.h"

namespace robian {

class NetworkView : public QWidget {
  Q_OBJECT

 public:
  explicit NetworkView(QWidget* parent = nullptr);

  void setParameters(const NetworkSpec& spec, const Parameters& p);
  // A new network (another shape, a fresh draw, a file): the scales fit it again.
  void resetScales() { weight_scale_ = bias_scale_ = 0.0; }
  const Parameters& parameters() const { return parameters_; }
  double weightScale() const { return weight_scale_; }
  // The lowest pixel row the drawing uses (its legend): within height() at any size.
  int contentBottom() const;
  QSize sizeHint() const override { return {420, 360}; }
  // What the cell at `pos` holds ("w h1 -> o2 = 0.123", "b o0 = ...", "T h3 = ... s"), or an
  // empty string off the cells: the tooltip's text.
  QString cellText(QPoint pos) const;

 protected:
  void paintEvent(QPaintEvent*) override;
  bool event(QEvent* e) override;  // the tooltip

 private:
  struct Layout {
    double margin, cell;
  };
  Layout layout() const;
  QString neuronName(int i) const;  // i0.., h0.., o0..

  NetworkSpec spec_;
  Parameters parameters_;
  double weight_scale_ = 0.0, bias_scale_ = 0.0;
};

}  // namespace robian
