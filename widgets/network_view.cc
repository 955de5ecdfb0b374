#include "widgets/network_view.h"

#include <QPainter>
#include <algorithm>
#include <cmath>

namespace robian {
namespace {

QColor diverging(double u) {  // u in [-1, 1]: blue, white, red
  u = std::clamp(u, -1.0, 1.0);
  const int k = static_cast<int>(255 * (1.0 - std::abs(u)));
  return u < 0 ? QColor(k, k, 255) : QColor(255, k, k);
}

}  // namespace

NetworkView::NetworkView(QWidget* parent) : QWidget(parent) { setMinimumSize(240, 200); }

void NetworkView::setParameters(const NetworkSpec& spec, const Parameters& p) {
  spec_ = spec;
  parameters_ = p;
  update();
}

void NetworkView::paintEvent(QPaintEvent*) {
  QPainter painter(this);
  painter.fillRect(rect(), palette().window());
  const int n = parameters_.neurons();
  if (n == 0) return;
  const int margin = 28, columns = n + 3;  // weights, a gap, bias, tau
  const double cell = std::min((width() - margin - 4) / static_cast<double>(columns),
                               (height() - margin - 4) / static_cast<double>(n));
  const auto w = parameters_.weights();
  const double scale = std::max(1e-12, w.cwiseAbs().maxCoeff());
  const double bias_scale = std::max(1e-12, parameters_.bias().cwiseAbs().maxCoeff());
  const double tau_max = std::max(spec_.dt * 1.0001, parameters_.tau().maxCoeff());
  painter.setPen(palette().windowText().color());
  painter.drawText(QRectF(margin, 2, n * cell, margin - 4), Qt::AlignCenter, "weights (from row to column)");
  painter.drawText(QRectF(margin + (n + 1) * cell, 2, cell, margin - 4), Qt::AlignCenter, "b");
  painter.drawText(QRectF(margin + (n + 2) * cell, 2, cell, margin - 4), Qt::AlignCenter, "T");
  const int inputs = spec_.topology.inputs, hidden = spec_.topology.hidden;
  auto name = [&](int i) {  // neurons: inputs, hidden, outputs
    return i < inputs            ? QString("i%1").arg(i)
           : i < inputs + hidden ? QString("h%1").arg(i - inputs)
                                 : QString("o%1").arg(i - inputs - hidden);
  };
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
  painter.drawText(QRectF(margin, margin + n * cell + 2, n * cell, 16), Qt::AlignLeft,
                   QString("|w| max %1, |b| max %2, T %3 to %4 s")
                       .arg(scale, 0, 'g', 3)
                       .arg(bias_scale, 0, 'g', 3)
                       .arg(parameters_.tau().segment(inputs, n - inputs).minCoeff(), 0, 'g', 3)
                       .arg(tau_max, 0, 'g', 3));
}

}  // namespace robian
