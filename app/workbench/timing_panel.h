// The workbench's task timing (§5.2, Fig. 9-11): one logic-analyser lane per task over an
// adjustable window, and the Fig. 10 table (count, mean, p99, max, late) of the run so far.
#pragma once

#include <QWidget>

#include "telemetry/telemetry.h"

class QTableWidget;

namespace robian {

class TimingLanes;

class TimingPanel : public QWidget {
  Q_OBJECT

 public:
  explicit TimingPanel(QWidget* parent = nullptr);

  TimingLanes* lanes() const { return lanes_; }
  void append(const TaskEvent& e);
  // Redraws the lanes (every display tick).
  void refresh();
  // The Fig. 10 table from the run's timing (the status's cadence).
  void showSummary(const TimingSummary& summary);

 private:
  TimingLanes* lanes_ = nullptr;
  QTableWidget* table_ = nullptr;
};

}  // namespace robian
