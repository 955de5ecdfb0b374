// The task-timing oscilloscope of Fig. 9 and 11: one logic-analyser lane per task (P, A', A,
// B, C, D', D), a bar where the task ran, overruns and deadline misses in red, over the newest few hundred
// milliseconds of wall time. Fed with TaskEvents by its owner; keeps a bounded ring of them.
#pragma once

#include <QWidget>
#include <array>
#include <vector>

#include "telemetry/telemetry.h"

namespace robian {

class TimingLanes : public QWidget {
  Q_OBJECT

 public:
  explicit TimingLanes(QWidget* parent = nullptr);

  void append(const TaskEvent& e);
  void setWindowSeconds(double seconds) {
    window_s_ = seconds;
    update();
  }
  double windowSeconds() const { return window_s_; }
  int eventCount() const { return size_; }
  int overrunCount() const { return overruns_; }

  QSize sizeHint() const override { return {640, 220}; }

  static constexpr int kCapacity = 8192;

 protected:
  void paintEvent(QPaintEvent*) override;

 private:
  std::vector<TaskEvent> events_;
  int head_ = 0, size_ = 0, overruns_ = 0;
  double window_s_ = 0.25;
  double newest_ = 0.0;
};

}  // namespace robian
