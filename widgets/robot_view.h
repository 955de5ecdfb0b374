// The trunk on screen (§2, Fig. 2-3 of the paper): the R3P torso in its sagittal plane (X0
// forward, Y0 up) and its frontal plane (Z0 lateral, Y0 up), side by side. Each mass on its rail
// between its stroke limits, at its measured position (filled) and its target (hollow); the mass
// whose rail leaves the plane is drawn where its rail crosses it. The external push on the trunk
// and the force the 6-axis sensor measures at O0 (less the trunk's weight) are arrows in each plane,
// both at one scale, with their values. On a biped (setLegs) the legs stand under the trunk on
// the ground line, each sole filled while it bears weight, the support's extent along the plane
// and the centre of pressure on it, with its margin; a fall says so. It draws one step sample,
// the newest of a live run or the reviewed run's at its slider.
#pragma once

#include <QWidget>
#include <array>
#include <optional>

#include "telemetry/telemetry.h"

namespace robian {

// What the view draws of a biped's lower body (m): plain numbers, so that the widgets need no plant.
struct LegsDrawing {
  double sensor_height = 0.95;  // O0 above the ground
  double hip_height = 0.88, ankle_height = 0.08;
  double hip_width = 0.20;  // between the hips, and the feet's centres
  double foot_length = 0.22, foot_width = 0.12, foot_height = 0.05, foot_ahead = 0.0;
};

class RobotView : public QWidget {
  Q_OBJECT

 public:
  explicit RobotView(QWidget* parent = nullptr);

  // The torso's geometry: where each mass sits at neutral (from O0, m), its stroke each side
  // (m), and where the push acts.
  void setTorso(const std::array<std::array<double, 3>, 3>& mass_neutral,
                const std::array<double, 3>& stroke_m, const std::array<double, 3>& push_point);
  // The trunk on legs (a biped), or bolted down (none).
  void setLegs(const std::optional<LegsDrawing>& legs);
  const std::optional<LegsDrawing>& legs() const { return legs_; }
  void showSample(const StepSample& s);
  const StepSample& sample() const { return sample_; }
  // The arrows' scale: this many newtons span a tenth of a metre of the drawing.
  static constexpr double kNewtonsPerDecimetre = 40.0;
  QSize sizeHint() const override { return {760, 420}; }

 protected:
  void paintEvent(QPaintEvent*) override;

 private:
  std::array<std::array<double, 3>, 3> neutral_{{{0.0, 0.3, 0.0}, {0.0, 0.1, 0.0}, {0.0, 0.3, 0.0}}};
  std::array<double, 3> stroke_{0.08, 0.08, 0.08};
  std::array<double, 3> push_point_{0.0, 0.3, 0.0};
  std::optional<LegsDrawing> legs_;
  StepSample sample_;
  void drawLegs(QPainter& p, int across, double cx, double base, double scale) const;
};

}  // namespace robian
