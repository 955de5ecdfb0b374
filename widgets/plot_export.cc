#include "widgets/plot_export.h"

#include <qwt_plot.h>
#include <qwt_plot_renderer.h>

#include <QFile>
#include <QFileInfo>
#include <QImage>
#include <QPainter>
#include <QPdfWriter>
#include <QPicture>
#include <QSvgGenerator>
#include <QWidget>
#include <filesystem>
#include <system_error>

namespace robian {
namespace {

constexpr double kDotsPerInch = 96.0;

// Draws `widget` filling `target` on `painter`.
void draw(QWidget* widget, QPainter& painter, const QRectF& target) {
  if (auto* plot = qobject_cast<QwtPlot*>(widget)) {
    QwtPlotRenderer renderer;
    renderer.setDiscardFlag(QwtPlotRenderer::DiscardBackground, false);
    renderer.render(plot, &painter, target);
    return;
  }
  // Drawn at the size asked where its layout lets it, then given back its own size; recorded as a
  // picture, which is scaled to the target if the layout held the widget at another size.
  const QSize own = widget->size();
  widget->resize(target.size().toSize());
  QPicture picture;
  QPainter recorder(&picture);
  widget->render(&recorder, QPoint(), QRegion(), QWidget::DrawWindowBackground | QWidget::DrawChildren);
  recorder.end();
  const QSize drawn = widget->size().expandedTo(QSize(1, 1));
  widget->resize(own);
  painter.save();
  painter.translate(target.topLeft());
  painter.scale(target.width() / drawn.width(), target.height() / drawn.height());
  painter.drawPicture(0, 0, picture);
  painter.restore();
}

}  // namespace

QString exportFormatsFilter() { return "Images (*.png *.jpg *.jpeg *.bmp);;PDF (*.pdf);;SVG (*.svg)"; }

QString exportPlot(QWidget* widget, const QString& path, QSize size) {
  if (widget == nullptr) return "no plot to export";
  if (size.width() < kMinExportPixels || size.height() < kMinExportPixels ||
      size.width() > kMaxExportPixels || size.height() > kMaxExportPixels)
    return QString("%1 x %2 pixels: each side must be in [%3, %4]")
        .arg(size.width())
        .arg(size.height())
        .arg(kMinExportPixels)
        .arg(kMaxExportPixels);
  const QString suffix = QFileInfo(path).suffix().toLower();
  const QRectF target(0, 0, size.width(), size.height());
  // Written beside the target, then renamed over it: a failed export destroys no earlier file.
  const QString partial = path + ".partial";
  bool drawn = false;
  if (suffix == "png" || suffix == "jpg" || suffix == "jpeg" || suffix == "bmp") {
    QImage image(size, QImage::Format_ARGB32);
    image.fill(Qt::white);
    QPainter painter(&image);
    draw(widget, painter, target);
    painter.end();
    drawn = image.save(partial, suffix == "jpeg" ? "JPG" : suffix.toUpper().toLatin1().constData());
  } else if (suffix == "pdf") {
    QPdfWriter pdf(partial);
    pdf.setResolution(static_cast<int>(kDotsPerInch));
    pdf.setPageMargins(QMarginsF());
    pdf.setPageSize(QPageSize(QSizeF(size) / kDotsPerInch * 25.4, QPageSize::Millimeter));
    QPainter painter;
    if (painter.begin(&pdf)) {
      draw(widget, painter, target);
      drawn = painter.end();
    }
  } else if (suffix == "svg") {
    QSvgGenerator svg;
    svg.setFileName(partial);
    svg.setSize(size);
    svg.setViewBox(target);
    svg.setResolution(static_cast<int>(kDotsPerInch));
    svg.setTitle(widget->windowTitle());
    QPainter painter;
    if (painter.begin(&svg)) {
      draw(widget, painter, target);
      drawn = painter.end();
    }
  } else {
    return QString("%1: the suffix says which format: .png, .jpg, .bmp, .pdf or .svg").arg(path);
  }
  // A writer that could not open its file says so only by an empty or absent file.
  if (!drawn || QFileInfo(partial).size() == 0) {
    QFile::remove(partial);
    return QString("%1: cannot write").arg(path);
  }
  // rename(2) replaces the target in one step: an earlier file is there until the new one is.
  std::error_code ec;
  std::filesystem::rename(partial.toStdString(), path.toStdString(), ec);
  if (ec) {
    QFile::remove(partial);
    return QString("%1: cannot write (%2)").arg(path, QString::fromStdString(ec.message()));
  }
  return {};
}

}  // namespace robian
