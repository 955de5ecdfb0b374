#include "widgets/learning_curve.h"

#include <qwt_legend.h>
#include <qwt_plot_curve.h>
#include <qwt_plot_grid.h>
#include <qwt_symbol.h>
#include <qwt_text.h>
#include <QPen>
#include <algorithm>
#include <cmath>
#include <limits>

namespace robian {
namespace {

QwtPlotCurve* curve(QwtPlot* plot, const QString& name, const QColor& color, Qt::PenStyle style,
                    QwtPlotCurve::CurveStyle shape) {
  auto* c = new QwtPlotCurve(name);
  c->setPen(QPen(color, style == Qt::SolidLine ? 2.0 : 1.5, style));
  c->setStyle(shape);
  c->setRenderHint(QwtPlotItem::RenderAntialiased);
  c->attach(plot);
  return c;
}

// Steps: each window's level held over the window, as the windows are.
void steps(const std::vector<double>& ends, const std::vector<double>& level, double window,
           QVector<double>& x, QVector<double>& y) {
  x.clear();
  y.clear();
  for (std::size_t i = 0; i < ends.size() && i < level.size(); ++i) {
    x << std::max(0.0, ends[i] - window) << ends[i];
    y << level[i] << level[i];
  }
}

}  // namespace

LearningCurve::LearningCurve(QWidget* parent) : QwtPlot(parent), next_end_(window_s_) {
  setTitle("learning curve: RMS force per window");
  setAxisTitle(QwtAxis::XBottom, "s from the start of learning");
  setAxisTitle(QwtAxis::YLeft, "RMS force (N)");
  insertLegend(new QwtLegend, QwtPlot::BottomLegend);
  auto* grid = new QwtPlotGrid;
  grid->setPen(QPen(QColor(200, 200, 200), 0.0, Qt::DotLine));
  grid->attach(this);
  none_ = curve(this, "none", QColor(120, 120, 120), Qt::DashLine, QwtPlotCurve::Lines);
  reflex_ = curve(this, "reflex", QColor(39, 174, 96), Qt::DashLine, QwtPlotCurve::Lines);
  oracle_ = curve(this, "oracle", QColor(41, 128, 185), Qt::DotLine, QwtPlotCurve::Lines);
  learned_ = curve(this, "learned", QColor(192, 57, 43), Qt::SolidLine, QwtPlotCurve::Lines);
  learned_->setSymbol(
      new QwtSymbol(QwtSymbol::Ellipse, QBrush(QColor(192, 57, 43)), QPen(Qt::NoPen), QSize(7, 7)));
  setMinimumHeight(220);
  redraw();
}

void LearningCurve::setWindowSeconds(double seconds) {
  window_s_ = seconds;
  restart();
}

void LearningCurve::restart() {
  t_.clear();
  for (auto& r : rms_) r.clear();
  sum_sq_ = {};
  count_ = 0;
  next_end_ = window_s_;
  redraw();
}

void LearningCurve::addSample(double t, const std::array<double, 3>& force) {
  if (!std::isfinite(t) || t < 0.0) return;
  while (t >= next_end_ - 1e-9) closeWindow();
  for (int a = 0; a < 3; ++a) sum_sq_[a] += force[a] * force[a];
  ++count_;
}

void LearningCurve::closeWindow() {
  if (count_ > 0) {
    t_.push_back(next_end_);
    for (int a = 0; a < 3; ++a) rms_[a].push_back(std::sqrt(sum_sq_[a] / static_cast<double>(count_)));
    sum_sq_ = {};
    count_ = 0;
  }
  next_end_ += window_s_;
  redraw();
}

void LearningCurve::setReferences(const ReferenceCurves& curves) {
  references_ = curves;
  redraw();
}

void LearningCurve::clearReferences() {
  references_.reset();
  redraw();
}

void LearningCurve::setAxis(int axis) {
  axis_ = std::clamp(axis, 0, 2);
  redraw();
}

double LearningCurve::fractionOfReflexReduction(int axis, int windows) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!references_) return nan;
  const auto& reflex = references_->reflex[axis];
  const auto& none = references_->none[axis];
  const std::size_t both = std::min({rms_[axis].size(), reflex.size(), none.size()});
  // Pooled mean squares of the newest windows with pushes in them (equal windows: equal weights).
  double learned_sq = 0.0, reflex_sq = 0.0, none_sq = 0.0;
  int used = 0;
  for (std::size_t i = both; i-- > 0 && used < windows;)
    if (none[i] > kQuietWindowN) {
      learned_sq += rms_[axis][i] * rms_[axis][i];
      reflex_sq += reflex[i] * reflex[i];
      none_sq += none[i] * none[i];
      ++used;
    }
  if (used == 0) return nan;
  const double reflex_reduction = 1.0 - std::sqrt(reflex_sq / none_sq);
  if (!(reflex_reduction > 1e-3)) return nan;
  return (1.0 - std::sqrt(learned_sq / none_sq)) / reflex_reduction;
}

void LearningCurve::redraw() {
  QVector<double> x, y;
  steps(t_, rms_[axis_], window_s_, x, y);
  learned_->setSamples(x, y);
  if (references_) {
    steps(references_->t, references_->none[axis_], window_s_, x, y);
    none_->setSamples(x, y);
    steps(references_->t, references_->reflex[axis_], window_s_, x, y);
    reflex_->setSamples(x, y);
    steps(references_->t, references_->oracle[axis_], window_s_, x, y);
    oracle_->setSamples(x, y);
  } else {
    for (QwtPlotCurve* c : {none_, reflex_, oracle_}) c->setSamples(QVector<double>{}, QVector<double>{});
  }
  const char* names[3] = {"X", "Y", "Z"};
  QString title = QString("learning curve, %1: RMS force per %2 s window").arg(names[axis_]).arg(window_s_);
  if (const double f = fractionOfReflexReduction(axis_); std::isfinite(f))
    title += QString(" (learned / reflex reduction, last 3 windows with pushes: %1, higher is better)")
                 .arg(f, 0, 'f', 2);
  setTitle(title);
  replot();
}

}  // namespace robian
