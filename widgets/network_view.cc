#include "widgets/network_view.h"

#include <QHelpEvent>
#include <QPainter>
#include <QToolTip>
#include <algorithm>
#include <cmath>

namespace robian {
namespace {

QColor diverging(double u) {  // u in [-1, 1]: blue, white, red
  u = std::clamp(u, -1.0, 1.0);
  const int k = static_cast<int>(255 * (1.0 - std::abs(u)));
  return u < 0 ? QColor(k, k, 255) : QColor(255, k, k);
}

// The 1-2-5 value at or above x (x > 0).
double nice_ceiling(double x) {
  const double decade = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * decade >= x * (1 - 1e-12)) return m * decade;
  return 10.0 * decade;
}

constexpr int kMargin = 28, kBelow = 34;  // the titles above; the legend and the names below

}  // namespace

NetworkView::NetworkView(QWidget* parent) : QWidget(parent) { setMinimumSize(240, 200); }

void NetworkView::setParameters(const NetworkSpec& spec, const Parameters& p) {
  if (p.neurons() != parameters_.neurons()) resetScales();
  spec_ = spec;
  parameters_ = p;
  if (p.neurons() > 0) {
    const double w = p.weights().cwiseAbs().maxCoeff(), b = p.bias().cwiseAbs().maxCoeff();
    if (w > weight_scale_) weight_scale_ = nice_ceiling(std::max(w, 1e-12));
    if (b > bias_scale_) bias_scale_ = nice_ceiling(std::max(b, 1e-12));
  }
  update();
}

NetworkView::Layout NetworkView::layout() const {
  const int n = std::max(1, parameters_.neurons()), columns = n + 3;  // weights, a gap, bias, tau
  const double cell = std::max(1.0, std::min((width() - kMargin - 4) / static_cast<double>(columns),
                                             (height() - kMargin - kBelow) / static_cast<double>(n)));
  return {static_cast<double>(kMargin), cell};
}

int NetworkView::contentBottom() const {
  const Layout l = layout();
  return static_cast<int>(std::ceil(l.margin + parameters_.neurons() * l.cell + 30));
}

QString NetworkView::neuronName(int i) const {
  const int inputs = spec_.topology.inputs, hidden = spec_.topology.hidden;
  return i < inputs            ? QString("i%1").arg(i)
         : i < inputs + hidden ? QString("h%1").arg(i - inputs)
                               : QString("o%1").arg(i - inputs - hidden);
}

QString NetworkView::cellText(QPoint pos) const {
  const int n = parameters_.neurons();
  if (n == 0) return {};
  const Layout l = layout();
  const double x = (pos.x() - l.margin) / l.cell, y = (pos.y() - l.margin) / l.cell;
  if (x < 0 || y < 0 || y >= n) return {};
  const int column = static_cast<int>(x), row = static_cast<int>(y);
  const bool driven = row >= spec_.topology.inputs;
  if (column < n)
    return QString("w %1 -> %2 = %3%4")
        .arg(neuronName(row), neuronName(column))
        .arg(parameters_.weights()(row, column), 0, 'g', 6)
        .arg(column < spec_.topology.inputs ? " (into an input: unused)" : "");
  if (column == n + 1)
    return QString("b %1 = %2%3")
        .arg(neuronName(row))
        .arg(parameters_.bias()[row], 0, 'g', 6)
        .arg(driven ? "" : " (an input's: unused)");
  if (column == n + 2)
    return QString("T %1 = %2 s%3")
        .arg(neuronName(row))
        .arg(parameters_.tau()[row], 0, 'g', 6)
        .arg(driven ? "" : " (an input's: unused)");
  return {};
}

bool NetworkView::event(QEvent* e) {
  if (e->type() == QEvent::ToolTip) {
    auto* help = static_cast<QHelpEvent*>(e);
    if (const QString text = cellText(help->pos()); !text.isEmpty())
      QToolTip::showText(help->globalPos(), text, this);
    else
      QToolTip::hideText();
    return true;
  }
  return QWidget::event(e);
}

void NetworkView::paintEvent(QPaintEvent*) {
  QPainter painter(this);
  painter.fillRect(rect(), palette().window());
  const int n = parameters_.neurons();
  if (n == 0) return;
  const Layout l = layout();
  const double margin = l.margin, cell = l.cell;
  const auto w = parameters_.weights();
  const double scale = std::max(1e-12, weight_scale_), bias_scale = std::max(1e-12, bias_scale_);
  const double tau_max = std::max(spec_.dt * 1.0001, parameters_.tau().maxCoeff());
  painter.setPen(palette().windowText().color());
  painter.drawText(QRectF(margin, 2, n * cell, margin - 4), Qt::AlignCenter, "weights (from row to column)");
  painter.drawText(QRectF(margin + (n + 1) * cell, 2, cell, margin - 4), Qt::AlignCenter, "b");
  painter.drawText(QRectF(margin + (n + 2) * cell, 2, cell, margin - 4), Qt::AlignCenter, "T");
  const int inputs = spec_.topology.inputs;
  auto name = [&](int i) { return neuronName(i); };
  if (cell >= 14)
    for (int j = 0; j < n; ++j)
      painter.drawText(QRectF(margin + j * cell, margin + n * cell + 16, cell, 14), Qt::AlignCenter, name(j));
  for (int i = 0; i < n; ++i) {
    painter.drawText(QRectF(0, margin + i * cell, margin - 2, cell), Qt::AlignRight | Qt::AlignVCenter,
                     name(i));
    for (int j = 0; j < n; ++j)
      painter.fillRect(QRectF(margin + j * cell, margin + i * cell, cell - 1, cell - 1),
                       diverging(w(i, j) / scale));
    painter.fillRect(QRectF(margin + (n + 1) * cell, margin + i * cell, cell - 1, cell - 1),
                     diverging(parameters_.bias()[i] / bias_scale));
    // log scale: dt -> white, tau_max -> dark green
    const double u =
        std::log(std::max(parameters_.tau()[i], spec_.dt) / spec_.dt) / std::log(tau_max / spec_.dt);
    const int k = static_cast<int>(255 * (1.0 - std::clamp(u, 0.0, 1.0)));
    painter.fillRect(QRectF(margin + (n + 2) * cell, margin + i * cell, cell - 1, cell - 1),
                     QColor(k, 255 - (255 - k) / 3, k));
  }
  painter.drawText(QRectF(margin, margin + n * cell + 2, width() - margin, 16), Qt::AlignLeft,
                   QString("colours: |w| to %1 (max %2), |b| to %3, T %4 to %5 s")
                       .arg(scale, 0, 'g', 3)
                       .arg(w.cwiseAbs().maxCoeff(), 0, 'g', 3)
                       .arg(bias_scale, 0, 'g', 3)
                       .arg(parameters_.tau().segment(inputs, n - inputs).minCoeff(), 0, 'g', 3)
                       .arg(tau_max, 0, 'g', 3));
}

}  // namespace robian
