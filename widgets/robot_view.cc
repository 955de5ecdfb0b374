#include "widgets/robot_view.h"

#include <QPainter>
#include <QPainterPath>
#include <algorithm>
#include <cmath>

namespace robian {
namespace {

const QColor kAxisColor[3] = {QColor(255, 90, 80), QColor(120, 200, 255), QColor(120, 240, 120)};
const QColor kPush(255, 200, 60), kSensor(230, 120, 255), kFrame(150, 170, 150), kSupport(120, 230, 160);

// An arrow from `from` to `to` (pixels), its head on `to`.
void arrow(QPainter& p, QPointF from, QPointF to, const QColor& color) {
  const QPointF d = to - from;
  const double length = std::hypot(d.x(), d.y());
  if (length < 2.0) return;
  p.setPen(QPen(color, 2.5));
  p.drawLine(from, to);
  const QPointF u = d / length, n(-u.y(), u.x());
  const double head = std::min(10.0, 0.4 * length);
  QPainterPath tip;
  tip.moveTo(to);
  tip.lineTo(to - head * u + 0.5 * head * n);
  tip.lineTo(to - head * u - 0.5 * head * n);
  tip.closeSubpath();
  p.fillPath(tip, color);
}

}  // namespace

RobotView::RobotView(QWidget* parent) : QWidget(parent) { setMinimumSize(400, 240); }

void RobotView::setTorso(const std::array<std::array<double, 3>, 3>& mass_neutral,
                         const std::array<double, 3>& stroke_m, const std::array<double, 3>& push_point) {
  neutral_ = mass_neutral;
  stroke_ = stroke_m;
  push_point_ = push_point;
  update();
}

void RobotView::setLegs(const std::optional<LegsDrawing>& legs) {
  legs_ = legs;
  update();
}

void RobotView::showSample(const StepSample& s) {
  sample_ = s;
  update();
}

void RobotView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing);
  p.fillRect(rect(), QColor(18, 24, 20));
  const StepSample& s = sample_;
  // Two planes: the horizontal axis of each (X in the sagittal, Z in the frontal), Y up in both.
  struct Plane {
    const char* title;
    int across;  // 0: X0, 2: Z0
    int out;     // the axis that leaves the plane
  };
  const Plane planes[2] = {{"sagittal plane (X0 forward, Y0 up)", 0, 2},
                           {"frontal plane (Z0 lateral, Y0 up)", 2, 0}};
  const double half_w = width() / 2.0;
  // Metres to pixels: the trunk (its top at the push point, plus the strokes) fills each half.
  const double reach = std::max({stroke_[0], stroke_[2], 0.05}) + 0.12;
  const double top = std::max({push_point_[1], neutral_[0][1], neutral_[2][1]}) + 0.08;
  const double head = 44, foot = legs_ ? 56 : 40;  // the titles and the key above, the values below
  // Below O0: 0.06 m of the mount, or the legs down to the ground.
  const double below = legs_ ? legs_->sensor_height + 0.02 : 0.06;
  const double wide = legs_ ? std::max(reach, 0.5 * (legs_->hip_width + legs_->foot_width) + 0.05) : reach;
  const double scale = std::min((half_w - 30) / (2 * wide), (height() - head - foot) / (top + 0.02 + below));
  // O0 where the drawing (from below it to the trunk's top) sits centred in its space.
  const double base =
      head + (height() - head - foot - (top + 0.02 + below) * scale) / 2 + (top + 0.02) * scale;
  for (int k = 0; k < 2; ++k) {
    const Plane& plane = planes[k];
    const double cx = half_w * k + half_w / 2;
    auto at = [&](double across_m, double up_m) {
      return QPointF(cx + across_m * scale, base - up_m * scale);
    };
    p.setPen(kFrame);
    p.drawText(QRectF(half_w * k, 6, half_w, 18), Qt::AlignHCenter, plane.title);
    if (legs_) drawLegs(p, plane.across, cx, base, scale);
    // The sensor at O0 and the trunk above it.
    p.fillRect(QRectF(at(-0.03, 0.0), at(0.03, -0.02)), QColor(90, 110, 90));
    p.setPen(QPen(kFrame, 1.5));
    p.drawRect(QRectF(at(-reach + 0.04, top - 0.02), at(reach - 0.04, 0.02)));
    p.drawText(at(0.035, -0.005), "O0");
    // Each mass on its rail.
    for (int a = 0; a < 3; ++a) {
      const auto& n = neutral_[a];
      const QColor c = kAxisColor[a];
      const double across = n[plane.across], up = n[1];
      const double box = 0.022 * scale;
      if (a == plane.out) {  // its rail leaves the plane: where it crosses it
        p.setPen(QPen(c.darker(150), 1.5));
        p.drawEllipse(at(across, up), box * 0.8, box * 0.8);
        p.drawText(at(across, up) + QPointF(box, -box),
                   QString("%1 %2 mm").arg(a == 0 ? "X" : "Z").arg(1e3 * s.position[a], 0, 'f', 1));
        continue;
      }
      const bool vertical = a == 1;
      auto along = [&](double d) { return vertical ? at(across, up + d) : at(across + d, up); };
      p.setPen(QPen(c.darker(200), 3));
      p.drawLine(along(-stroke_[a]), along(stroke_[a]));
      p.setPen(QPen(c, 2));
      const QPointF tick = vertical ? QPointF(6, 0) : QPointF(0, 6);
      for (double end : {-stroke_[a], stroke_[a]})
        p.drawLine(along(end) - tick, along(end) + tick);  // the limits
      const double position = std::clamp(s.position[a], -1.5 * stroke_[a], 1.5 * stroke_[a]);
      const double target = std::clamp(s.target[a], -1.5 * stroke_[a], 1.5 * stroke_[a]);
      p.setPen(QPen(c, 1.5, Qt::DashLine));
      p.setBrush(Qt::NoBrush);
      p.drawRect(QRectF(along(target) - QPointF(box / 2, box / 2), QSizeF(box, box)));
      p.setPen(Qt::NoPen);
      p.setBrush(c);
      p.drawRect(QRectF(along(position) - QPointF(box * 0.4, box * 0.4), QSizeF(box * 0.8, box * 0.8)));
      p.setBrush(Qt::NoBrush);
      p.setPen(c);
      p.drawText(along(stroke_[a]) + (vertical ? QPointF(8, 4) : QPointF(-10, -10)),
                 QString("%1 %2 mm").arg("XYZ"[a]).arg(1e3 * s.position[a], 0, 'f', 1));
    }
    // The push on the trunk, and the force at the sensor, at one scale.
    const double m_per_N = 0.1 / kNewtonsPerDecimetre;
    const QPointF push_at = at(push_point_[plane.across], push_point_[1]);
    const QPointF push(s.external[plane.across] * m_per_N * scale, -s.external[1] * m_per_N * scale);
    arrow(p, push_at - push, push_at, kPush);  // pointing at the trunk where it acts
    const QPointF o0 = at(0.0, 0.0);
    arrow(p, o0, o0 + QPointF(s.force[plane.across] * m_per_N * scale, -s.force[1] * m_per_N * scale),
          kSensor);
    p.setPen(kPush);
    p.drawText(QPointF(half_w * k + 10, height() - 22), QString("push %1 %2 N, Y %3 N")
                                                            .arg(plane.across == 0 ? "X" : "Z")
                                                            .arg(s.external[plane.across], 0, 'f', 1)
                                                            .arg(s.external[1], 0, 'f', 1));
    if (legs_ && s.bearing >= 0) {
      p.setPen(s.fallen ? QColor(255, 80, 80) : kSupport);
      p.drawText(QPointF(half_w * k + 10, height() - 38),
                 s.fallen ? QString("FALLEN")
                          : QString("CoP %1 %2 mm, margin %3 mm")
                                .arg(plane.across == 0 ? "X" : "Z")
                                .arg(1e3 * s.cop[plane.across == 0 ? 0 : 1], 0, 'f', 1)
                                .arg(1e3 * s.margin_m, 0, 'f', 1));
    }
    p.setPen(kSensor);
    p.drawText(QPointF(half_w * k + 10, height() - 6), QString("sensor F_%1 %2 N, F_Y %3 N")
                                                           .arg(plane.across == 0 ? "X" : "Z")
                                                           .arg(s.force[plane.across], 0, 'f', 1)
                                                           .arg(s.force[1], 0, 'f', 1));
  }
  p.setPen(kFrame);
  p.drawText(QRectF(0, 24, width(), 16), Qt::AlignHCenter,
             QString("t = %1 s   filled: measured, dashed: target; arrows %2 N per 0.1 m")
                 .arg(s.time, 0, 'f', 2)
                 .arg(kNewtonsPerDecimetre, 0, 'f', 0));
}

// The legs in one plane (`across` 0: sagittal, 2: frontal), straight as their servos hold them,
// the soles on the ground line (filled while bearing), the support's extent along the plane and
// the centre of pressure on it.
void RobotView::drawLegs(QPainter& p, int across, double cx, double base, double scale) const {
  const LegsDrawing& l = *legs_;
  const StepSample& s = sample_;
  auto at = [&](double across_m, double up_m) {  // from O0, up_m above the ground
    return QPointF(cx + across_m * scale, base - (up_m - l.sensor_height) * scale);
  };
  // Sagittal: the two legs one behind the other; frontal: side by side, Z to the right as the
  // frontal plane's axis (the right foot, -Z, on the left).
  const double side[2] = {across == 0 ? 0.0 : -0.5 * l.hip_width, across == 0 ? 0.0 : 0.5 * l.hip_width};
  p.setPen(QPen(kFrame.darker(130), 1.5));
  p.drawLine(at(-0.5 * (l.hip_width + 0.1), l.hip_height), at(0.5 * (l.hip_width + 0.1), l.hip_height));
  p.drawLine(at(0.0, l.hip_height), at(0.0, l.sensor_height));  // the pelvis up to O0
  double lo = INFINITY, hi = -INFINITY;
  for (int f = 0; f < 2; ++f) {
    p.setPen(QPen(kFrame, 4));
    p.drawLine(at(side[f], l.hip_height), at(side[f], l.ankle_height));
    const double centre = across == 0 ? l.foot_ahead : side[f];
    const double half = 0.5 * (across == 0 ? l.foot_length : l.foot_width);
    const bool bearing = s.bearing >= 0 && (s.bearing >> f & 1);
    const QRectF sole(at(centre - half, l.foot_height), at(centre + half, 0.0));
    p.setPen(QPen(kSupport, 1.5));
    p.setBrush(bearing ? QBrush(kSupport.darker(160)) : Qt::NoBrush);
    p.drawRect(sole);
    p.setBrush(Qt::NoBrush);
    if (bearing) lo = std::min(lo, centre - half), hi = std::max(hi, centre + half);
  }
  p.setPen(QPen(kFrame.darker(160), 1));
  p.drawLine(at(-0.5 * l.hip_width - 0.3, 0.0) - QPointF(0, -1),
             at(0.5 * l.hip_width + 0.3, 0.0) - QPointF(0, -1));
  if (s.bearing < 0 || s.fallen) return;
  if (lo < hi) {  // the support along this plane's axis
    p.setPen(QPen(kSupport, 4));
    p.drawLine(at(lo, 0.0) + QPointF(0, 5), at(hi, 0.0) + QPointF(0, 5));
  }
  const double cop = s.cop[across == 0 ? 0 : 1];
  if (std::isfinite(cop)) {
    const QPointF c = at(cop, 0.0) + QPointF(0, 5);
    QPainterPath mark;
    mark.moveTo(c);
    mark.lineTo(c + QPointF(-6, 10));
    mark.lineTo(c + QPointF(6, 10));
    mark.closeSubpath();
    p.fillPath(mark, s.margin_m > 0 ? kSupport.lighter(130) : QColor(255, 80, 80));
  }
}

}  // namespace robian
