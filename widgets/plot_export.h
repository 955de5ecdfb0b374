// Any plot of the workbench to a file at a chosen size: PNG, JPEG or BMP in pixels, PDF or SVG as
// vectors (the size taken at 96 dots per inch). Each is laid out again at that size, so that its
// fonts and ticks keep their size: a QwtPlot by QwtPlotRenderer, another widget (the timing lanes,
// the network) resized for the drawing and given its own size back.
#pragma once

#include <QSize>
#include <QString>

class QWidget;

namespace robian {

inline constexpr int kMinExportPixels = 64, kMaxExportPixels = 10000;

// The formats, by the file name's suffix (case ignored), for a file dialog's filter.
QString exportFormatsFilter();

// Writes `widget` to `path` at `size`; an empty string, or the error naming what is wrong (the
// suffix, the size, the file): nothing is left behind by a failed export.
QString exportPlot(QWidget* widget, const QString& path, QSize size);

}  // namespace robian
