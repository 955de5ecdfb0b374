#include "widgets/scope.h"

#include <qwt_legend.h>
#include <qwt_legend_label.h>
#include <qwt_picker_machine.h>
#include <qwt_plot_canvas.h>
#include <qwt_plot_curve.h>
#include <qwt_plot_grid.h>
#include <qwt_plot_marker.h>
#include <qwt_plot_panner.h>
#include <qwt_plot_picker.h>
#include <qwt_plot_renderer.h>
#include <qwt_plot_textlabel.h>
#include <qwt_plot_zoomer.h>
#include <qwt_scale_draw.h>
#include <qwt_symbol.h>
#include <qwt_text.h>

#include <QEvent>
#include <QImage>
#include <QKeyEvent>
#include <QPainter>
#include <QTextStream>
#include <algorithm>
#include <cmath>

namespace robian {
namespace {

// The cursor's read-out: time, then every shown channel's value at that time.
class ReadoutPicker : public QwtPlotPicker {
 public:
  ReadoutPicker(Scope* scope, QWidget* canvas)
      : QwtPlotPicker(QwtAxis::XBottom, QwtAxis::YLeft, QwtPicker::CrossRubberBand, QwtPicker::AlwaysOn,
                      canvas),
        scope_(scope) {
    setStateMachine(new QwtPickerTrackerMachine);
    setTrackerPen(QPen(Qt::black));
  }

 protected:
  QwtText trackerTextF(const QPointF& p) const override {
    QwtText t(scope_->readout(p.x()));
    t.setBackgroundBrush(QColor(255, 255, 255, 200));
    return t;
  }

 private:
  Scope* scope_;
};

// A left axis that names its whole-numbered ticks (an event timeline's rows).
class RowScaleDraw : public QwtScaleDraw {
 public:
  explicit RowScaleDraw(const QStringList& names) : names_(names) {}
  QwtText label(double v) const override {
    const int row = static_cast<int>(std::lround(v));
    if (std::abs(v - row) > 1e-6 || row < 1 || row > names_.size()) return {};
    return QwtText(names_[row - 1]);
  }

 private:
  QStringList names_;
};

// The newest value at or before t of a time-ordered series; the first if t comes before it.
double valueAt(const QVector<double>& t, const QVector<double>& v, double at) {
  const auto after = std::upper_bound(t.begin(), t.end(), at);
  return v[static_cast<int>(after == t.begin() ? 0 : after - t.begin() - 1)];
}

}  // namespace

Scope::Scope(const QString& title, const QString& unit, QWidget* parent) : QwtPlot(parent) {
  QwtText t(title);
  QFont f = t.font();
  f.setPointSize(10);
  t.setFont(f);
  setTitle(t);
  setCanvasBackground(QColor(18, 24, 20));  // an oscilloscope's dark screen
  setAxisTitle(QwtAxis::XBottom, "t (s)");
  setAxisTitle(QwtAxis::YLeft, unit);
  setAxisAutoScale(QwtAxis::YLeft, true);
  auto* grid = new QwtPlotGrid;
  grid->setMajorPen(QColor(60, 80, 60), 0, Qt::DotLine);
  grid->attach(this);

  auto* legend = new QwtLegend;
  legend->setDefaultItemMode(QwtLegendData::Checkable);
  insertLegend(legend, QwtPlot::BottomLegend);
  connect(legend, &QwtLegend::checked, this, [this](const QVariant& info, bool on, int) {
    if (QwtPlotItem* item = infoToItem(info)) {
      item->setVisible(on);
      replot();
    }
  });

  zoomer_ = new QwtPlotZoomer(canvas());
  zoomer_->setRubberBandPen(QPen(Qt::white));
  zoomer_->setTrackerMode(QwtPicker::AlwaysOff);
  // Right button pans; control + right zooms back out.
  zoomer_->setMousePattern(QwtEventPattern::MouseSelect2, Qt::RightButton, Qt::ControlModifier);
  zoomer_->setMousePattern(QwtEventPattern::MouseSelect3, Qt::NoButton);
  connect(zoomer_, &QwtPlotZoomer::zoomed, this, [this](const QRectF&) { setPaused(true); });
  panner_ = new QwtPlotPanner(canvas());
  panner_->setMouseButton(Qt::RightButton);
  connect(panner_, &QwtPlotPanner::panned, this, [this](int, int) { setPaused(true); });
  picker_ = new ReadoutPicker(this, canvas());

  QwtText label("paused - double-click to resume");
  label.setColor(QColor(255, 200, 0));
  label.setRenderFlags(Qt::AlignRight | Qt::AlignTop);
  pausedLabel_ = new QwtPlotTextLabel;
  pausedLabel_->setText(label);
  pausedLabel_->attach(this);
  pausedLabel_->hide();

  canvas()->installEventFilter(this);
  canvas()->setFocusPolicy(Qt::ClickFocus);
  setAxisScale(QwtAxis::XBottom, 0.0, window_s_);
}

int Scope::addChannel(const QString& name, const QColor& color) {
  Channel c;
  c.name = name;
  c.curve = new QwtPlotCurve(name);
  c.curve->setPen(color, 1.5);
  c.curve->setRenderHint(QwtPlotItem::RenderAntialiased, false);
  // Time series are ordered in x: Qwt may weed the points that fall on one pixel column.
  c.curve->setPaintAttribute(QwtPlotCurve::FilterPointsAggressive, true);
  c.curve->attach(this);
  c.t.assign(capacity_, 0.0);
  c.v.assign(capacity_, 0.0);
  channels_.push_back(std::move(c));
  if (auto* legend = qobject_cast<QwtLegend*>(this->legend()))
    if (auto* label = qobject_cast<QwtLegendLabel*>(legend->legendWidget(itemToInfo(channels_.back().curve))))
      label->setChecked(true);
  return channelCount() - 1;
}

void Scope::append(int channel, double t, double value) {
  Channel& c = channels_[channel];
  c.t[c.head] = t;
  c.v[c.head] = value;
  c.head = (c.head + 1) % capacity_;
  c.size = std::min(c.size + 1, capacity_);
  newest_t_ = std::max(newest_t_, t);
}

void Scope::setChannelDots(int channel) {
  QwtPlotCurve* curve = channels_[channel].curve;
  curve->setStyle(QwtPlotCurve::NoCurve);
  curve->setPaintAttribute(QwtPlotCurve::FilterPointsAggressive, false);  // each event is one
  curve->setSymbol(
      new QwtSymbol(QwtSymbol::Ellipse, QBrush(curve->pen().color()), QPen(Qt::NoPen), QSize(7, 7)));
  curve->setLegendAttribute(QwtPlotCurve::LegendShowLine, false);
  curve->setLegendAttribute(QwtPlotCurve::LegendShowSymbol, true);
}

void Scope::setRows(const QStringList& names) {
  rows_ = true;
  setAxisScaleDraw(QwtAxis::YLeft, new RowScaleDraw(names));
  setAxisAutoScale(QwtAxis::YLeft, false);
  setAxisScale(QwtAxis::YLeft, 0.5, names.size() + 0.5, 1.0);
  replot();
}

void Scope::addOverlay(const QString& name, const QColor& color, const QVector<double>& t,
                       const QVector<double>& v, Qt::PenStyle style) {
  Overlay o{name, new QwtPlotCurve(name), t, v};
  o.curve->setPen(color, 1.2, style);
  o.curve->setRenderHint(QwtPlotItem::RenderAntialiased, false);
  o.curve->setPaintAttribute(QwtPlotCurve::FilterPointsAggressive, true);
  o.curve->setSamples(t, v);
  o.curve->attach(this);
  overlays_.push_back(std::move(o));
  if (auto* legend = qobject_cast<QwtLegend*>(this->legend()))
    if (auto* label = qobject_cast<QwtLegendLabel*>(legend->legendWidget(itemToInfo(overlays_.back().curve))))
      label->setChecked(true);
  refresh();
}

void Scope::clearOverlays() {
  for (Overlay& o : overlays_) {
    o.curve->detach();
    delete o.curve;
  }
  overlays_.clear();
  refresh();
}

QString Scope::overlayName(int i) const { return overlays_.at(static_cast<std::size_t>(i)).name; }

void Scope::setCapacity(int samples) {
  capacity_ = std::max(1, samples);
  for (Channel& c : channels_) {
    c.t.assign(capacity_, 0.0);
    c.v.assign(capacity_, 0.0);
  }
  clear();
}

void Scope::showUntil(std::optional<double> t1) {
  view_end_ = t1;
  refresh();
}

void Scope::clear() {
  for (Channel& c : channels_) c.head = c.size = 0;
  view_end_.reset();
  for (QwtPlotMarker* m : markers_) {
    m->detach();
    delete m;
  }
  markers_.clear();
  newest_t_ = 0.0;
  refresh();
}

QString Scope::readout(double t) const {
  QString text = QString("t = %1 s").arg(t, 0, 'f', 3);
  for (const Channel& c : channels_) {
    if (!c.curve->isVisible() || c.size == 0) continue;
    // The newest sample at or before t.
    double value = c.v[(c.head - c.size + capacity_) % capacity_];
    for (int i = 0; i < c.size; ++i) {
      const int k = (c.head - c.size + i + capacity_) % capacity_;
      if (c.t[k] > t) break;
      value = c.v[k];
    }
    text += QString("\n%1: %2").arg(c.name).arg(value, 0, 'g', 4);
  }
  for (const Overlay& o : overlays_)
    if (o.curve->isVisible() && !o.t.isEmpty())
      text += QString("\n%1: %2").arg(o.name).arg(valueAt(o.t, o.v, t), 0, 'g', 4);
  return text;
}

double Scope::latest(int channel) const {
  const Channel& c = channels_[channel];
  return c.size ? c.v[(c.head - 1 + capacity_) % capacity_] : 0.0;
}

double Scope::peakIn(int channel, double t0, double t1) const {
  const Channel& c = channels_[channel];
  double peak = 0.0;
  for (int i = 0; i < c.size; ++i) {
    const int k = (c.head - c.size + i + capacity_) % capacity_;
    if (c.t[k] >= t0 && c.t[k] <= t1) peak = std::max(peak, std::abs(c.v[k]));
  }
  return peak;
}

QString Scope::markerLabel(int i) const { return markers_.at(static_cast<std::size_t>(i))->label().text(); }
Qt::Alignment Scope::markerAlignment(int i) const {
  return markers_.at(static_cast<std::size_t>(i))->labelAlignment();
}

void Scope::addMarker(double t, const QString& label) {
  if (!markers_.empty() && std::abs(t - markers_.back()->xValue()) < kMarkerMerge_s) {
    QwtPlotMarker* last = markers_.back();
    QStringList lines = last->label().text().split('\n');
    const QString kind = label.section(' ', 0, 0);
    lines.removeIf([&](const QString& line) { return line.section(' ', 0, 0) == kind; });
    lines << label;
    QwtText text(lines.join('\n'));
    text.setColor(QColor(230, 230, 230));
    text.setRenderFlags(Qt::AlignLeft | Qt::AlignTop);
    last->setLabel(text);  // (at the first one's time)
    return;
  }
  constexpr std::size_t kMaxMarkers = 32;
  if (markers_.size() == kMaxMarkers) {
    markers_.front()->detach();
    delete markers_.front();
    markers_.erase(markers_.begin());
  }
  auto* m = new QwtPlotMarker;
  m->setLineStyle(QwtPlotMarker::VLine);
  m->setLinePen(QColor(255, 255, 255, 160), 1, Qt::DashLine);
  m->setXValue(t);
  QwtText text(label);
  text.setColor(QColor(230, 230, 230));
  m->setLabel(text);
  m->setLabelAlignment(Qt::AlignRight | Qt::AlignTop);
  m->attach(this);
  markers_.push_back(m);
}

void Scope::setReadout(bool on) {
  picker_->setEnabled(on);
  canvas()->update();
}

void Scope::setWindowSeconds(double seconds) {
  if (!(seconds > 0) || !std::isfinite(seconds)) return;
  window_s_ = seconds;
  refresh();
}

void Scope::setChannelVisible(int channel, bool on) {
  channels_[channel].curve->setVisible(on);
  if (auto* legend = qobject_cast<QwtLegend*>(this->legend()))
    if (auto* label =
            qobject_cast<QwtLegendLabel*>(legend->legendWidget(itemToInfo(channels_[channel].curve))))
      label->setChecked(on);
  replot();
}

bool Scope::channelVisible(int channel) const { return channels_[channel].curve->isVisible(); }

void Scope::setPaused(bool paused) {
  if (paused == paused_) return;
  paused_ = paused;
  pausedLabel_->setVisible(paused);
  if (!paused) {
    if (!rows_) setAxisAutoScale(QwtAxis::YLeft, true);
    refresh();
    zoomer_->setZoomBase(false);
  } else {
    replot();
  }
  emit pausedChanged(paused);
}

void Scope::copyVisible(const Channel& c, double t0, double t1, QVector<double>& x,
                        QVector<double>& y) const {
  x.clear();
  y.clear();
  for (int i = 0; i < c.size; ++i) {
    const int k = (c.head - c.size + i + capacity_) % capacity_;
    if (c.t[k] < t0 || c.t[k] > t1) continue;
    x.push_back(c.t[k]);
    y.push_back(c.v[k]);
  }
}

void Scope::refresh() {
  if (paused_) return;  // the frozen view stays as the user left it
  const double t1 = view_end_ ? *view_end_ : std::max(newest_t_, window_s_), t0 = t1 - window_s_;
  QVector<double> x, y;
  bool any = false;
  for (Channel& c : channels_) {
    copyVisible(c, t0, t1, x, y);
    c.curve->setSamples(x, y);
    any = any || !x.isEmpty();
  }
  for (const Overlay& o : overlays_) any = any || !o.t.isEmpty();
  // Nothing to show: a plain -1..1, not the autoscaler's 0..1000 of no data. (A timeline's rows stay.)
  if (!rows_ && !any)
    setAxisScale(QwtAxis::YLeft, -1.0, 1.0);
  else if (!rows_ && !axisAutoScale(QwtAxis::YLeft))
    setAxisAutoScale(QwtAxis::YLeft, true);
  setAxisScale(QwtAxis::XBottom, t0, t1);
  // A label right of its line, but left of it in the window's last quarter: never cut by the edge.
  for (QwtPlotMarker* m : markers_)
    m->setLabelAlignment((m->xValue() > t1 - 0.25 * window_s_ ? Qt::AlignLeft : Qt::AlignRight) |
                         Qt::AlignTop);
  replot();
}

QString Scope::visibleRangeCsv() const {
  const QwtInterval range = axisInterval(QwtAxis::XBottom);
  QString out;
  QTextStream s(&out);
  s << "time";
  for (const Channel& c : channels_) s << "," << c.name;
  s << "\n";
  if (channels_.empty()) return out;
  QVector<double> x0, y0;
  copyVisible(channels_[0], range.minValue(), range.maxValue(), x0, y0);
  std::vector<QVector<double>> xs(channels_.size()), ys(channels_.size());
  for (std::size_t i = 0; i < channels_.size(); ++i)
    copyVisible(channels_[i], range.minValue(), range.maxValue(), xs[i], ys[i]);
  std::vector<int> cursor(channels_.size(), 0);
  for (int r = 0; r < x0.size(); ++r) {
    s << QString::number(x0[r], 'f', 4);
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      while (cursor[i] + 1 < xs[i].size() && xs[i][cursor[i] + 1] <= x0[r]) ++cursor[i];
      s << "," << (xs[i].isEmpty() ? 0.0 : ys[i][cursor[i]]);
    }
    s << "\n";
  }
  return out;
}

bool Scope::eventFilter(QObject* object, QEvent* event) {
  if (object == canvas()) {
    if (event->type() == QEvent::MouseButtonDblClick) {
      setPaused(false);
      return true;
    }
    if (event->type() == QEvent::KeyPress && static_cast<QKeyEvent*>(event)->key() == Qt::Key_Space) {
      togglePause();
      return true;
    }
  }
  return QwtPlot::eventFilter(object, event);
}

}  // namespace robian
