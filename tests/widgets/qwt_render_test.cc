// The setup's promise that Qwt is built for Qt 6 and usable: a QwtPlot with a curve renders
// into an image, and the curve's pixels are there.
#include <qwt_global.h>
#include <qwt_plot.h>
#include <qwt_plot_curve.h>
#include <qwt_plot_renderer.h>
#include <QApplication>
#include <QImage>
#include <QPainter>
#include <QtTest/QtTest>

class QwtRender : public QObject {
  Q_OBJECT
 private slots:
  void versionIsAtLeast62() { QVERIFY(QWT_VERSION >= 0x060200); }

  void plotRendersItsCurve() {
    QwtPlot plot;
    plot.setCanvasBackground(Qt::white);
    auto* curve = new QwtPlotCurve("F_X");
    curve->setPen(QColor(255, 0, 0), 3);
    QVector<double> x, y;
    for (int i = 0; i <= 100; ++i) {
      x << i * 0.01;
      y << std::sin(6.28 * i * 0.01);
    }
    curve->setSamples(x, y);
    curve->attach(&plot);
    plot.resize(400, 300);
    plot.replot();

    QImage image(400, 300, QImage::Format_ARGB32);
    image.fill(Qt::white);
    QwtPlotRenderer renderer;
    renderer.renderTo(&plot, image);
    int red = 0;
    for (int r = 0; r < image.height(); ++r)
      for (int c = 0; c < image.width(); ++c) {
        const QColor px = image.pixelColor(c, r);
        if (px.red() > 200 && px.green() < 80 && px.blue() < 80) ++red;
      }
    QVERIFY2(red > 200, qPrintable(QString("only %1 curve pixels").arg(red)));
  }
};

QTEST_MAIN(QwtRender)
#include "qwt_render_test.moc"
