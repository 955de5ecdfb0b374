#include "widgets/timing_lanes.h"

#include <QPainter>
#include <algorithm>

namespace robian {
namespace {

struct Lane {
  Task task;
  const char* label;
};
// The paper's order: P, then the learning task's stages with their waits.
constexpr std::array<Lane, 8> kLanes{{{Task::kPropagation, "P"},
                                      {Task::kWaitPhotograph, "A'"},
                                      {Task::kPhotograph, "A"},
                                      {Task::kBackprop, "B"},
                                      {Task::kGradient, "C"},
                                      {Task::kWaitUpdate, "D'"},
                                      {Task::kUpdate, "D"},
                                      {Task::kReplay, "R"}}};

int lane_of(Task t) {
  for (int i = 0; i < static_cast<int>(kLanes.size()); ++i)
    if (kLanes[i].task == t) return i;
  return -1;
}

}  // namespace

TimingLanes::TimingLanes(QWidget* parent) : QWidget(parent), events_(kCapacity) {
  setMinimumHeight(160);
  setAutoFillBackground(false);
}

void TimingLanes::append(const TaskEvent& e) {
  events_[head_] = e;
  head_ = (head_ + 1) % kCapacity;
  size_ = std::min(size_ + 1, kCapacity);
  newest_ = std::max(newest_, e.end);
  if (e.flags & TaskEvent::kOverrun) ++overruns_;
}

void TimingLanes::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(18, 24, 20));
  const int label_w = 34, top = 6, bottom = 22;
  const int lanes = static_cast<int>(kLanes.size());
  const double lane_h = (height() - top - bottom) / static_cast<double>(lanes);
  const double t1 = newest_, t0 = t1 - window_s_;
  const double width = std::max(1, this->width() - label_w - 6);
  auto x_of = [&](double t) { return label_w + (t - t0) / window_s_ * width; };

  p.setPen(QColor(160, 200, 160));
  for (int i = 0; i < lanes; ++i) {
    const double y = top + i * lane_h;
    p.drawText(QRectF(2, y, label_w - 4, lane_h), Qt::AlignVCenter | Qt::AlignRight, kLanes[i].label);
    p.setPen(QColor(50, 70, 50));
    p.drawLine(QPointF(label_w, y + lane_h - 2), QPointF(label_w + width, y + lane_h - 2));
    p.setPen(QColor(160, 200, 160));
  }
  // The scale: milliseconds back from now.
  for (int k = 0; k <= 5; ++k) {
    const double t = t0 + window_s_ * k / 5.0;
    const QString label = QString("%1 ms").arg((t - t1) * 1e3, 0, 'f', 0);
    // Centred under its tick, but inside the widget: "0 ms" at the right edge was cut.
    const double w = p.fontMetrics().horizontalAdvance(label);
    p.drawText(QPointF(std::clamp(x_of(t) - w / 2, 0.0, this->width() - w - 2), height() - 6), label);
  }
  for (int i = 0; i < size_; ++i) {
    const TaskEvent& e = events_[(head_ - size_ + i + kCapacity) % kCapacity];
    if (e.end < t0) continue;
    const int lane = lane_of(e.task);
    if (lane < 0) continue;
    const double y = top + lane * lane_h + 3;
    const double x0 = x_of(std::max(e.start, t0)), x1 = std::max(x0 + 1.5, x_of(e.end));  // always visible
    const bool late = e.flags & (TaskEvent::kOverrun | TaskEvent::kDeadlineMiss);
    p.fillRect(QRectF(x0, y, x1 - x0, lane_h - 8), late ? QColor(230, 60, 50) : QColor(90, 230, 120));
  }
}

}  // namespace robian
