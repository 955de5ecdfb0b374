// The network at a glance: the weights w_ij as a heat map (row i = from, column j = to; blue
// negative, red positive, scaled to the largest |w|), then the biases and the time constants as
// two more columns (time constants on a log scale from dt to their maximum). Updated live by
// its owner with setParameters().
#pragma once

#include <QWidget>

#include "engine/ctrnn.h"

namespace robian {

class NetworkView : public QWidget {
  Q_OBJECT

 public:
  explicit NetworkView(QWidget* parent = nullptr);

  void setParameters(const NetworkSpec& spec, const Parameters& p);
  const Parameters& parameters() const { return parameters_; }
  QSize sizeHint() const override { return {420, 360}; }

 protected:
  void paintEvent(QPaintEvent*) override;

 private:
  NetworkSpec spec_;
  Parameters parameters_;
};

}  // namespace robian
