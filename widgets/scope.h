// A numerical oscilloscope in the manner of the paper's supervision interface (§5.1, Fig. 9):
// a Qwt plot of a few channels against time, fed from samples the owner appends, in roll mode
// over an adjustable window.
//
// - Storage: one bounded ring of (t, value) per channel, owned here; nothing grows without
//   bound however long the engine runs.
// - Display: refresh() replots at most once per call (the owner calls it on its display
//   timer); appending only stores.
// - Pause and resume (togglePause(), also the space bar on the canvas); zooming (left drag) or
//   panning (right drag) pauses the view and shows "paused" in the corner; double-click on the
//   canvas resumes.
// - A cursor (hover) reads out time and the value of every shown channel; clicking a legend
//   entry shows or hides its channel.
#pragma once

#include <qwt_plot.h>
#include <QString>
#include <QStringList>
#include <QVector>
#include <QWidget>
#include <optional>
#include <vector>

class QwtPlotCurve;
class QwtPlotZoomer;
class QwtPlotPanner;
class QwtPlotPicker;
class QwtPlotTextLabel;
class QwtPlotMarker;

namespace robian {

class Scope : public QwtPlot {
  Q_OBJECT

 public:
  explicit Scope(const QString& title, const QString& unit, QWidget* parent = nullptr);

  // Adds a channel; returns its index for append().
  int addChannel(const QString& name, const QColor& color);
  int channelCount() const { return static_cast<int>(channels_.size()); }
  const QString& channelName(int channel) const { return channels_[channel].name; }

  void append(int channel, double t, double value);
  // The channel as dots at its samples, not a line through them (events on a timeline).
  void setChannelDots(int channel);
  // The left axis as named rows (the first at 1, at the bottom), fixed, never autoscaled: an
  // event timeline, each kind of event a channel of dots at its row.
  void setRows(const QStringList& names);

  // A dashed curve from elsewhere (another run, a reference's trace) over the channels, drawn
  // whole, with its own legend entry and its value in the cursor's read-out. clearOverlays()
  // removes them all; clear() keeps them (they are not this scope's samples).
  void addOverlay(const QString& name, const QColor& color, const QVector<double>& t,
                  const QVector<double>& v, Qt::PenStyle style = Qt::DashLine);
  void clearOverlays();
  int overlayCount() const { return static_cast<int>(overlays_.size()); }
  QString overlayName(int i) const;
  // Forgets every channel's samples and the markers: a run that starts over at time 0 (else
  // the window would stay on the earlier run's newest time until the new one reached it).
  void clear();
  // The samples a channel holds now (oldest first), for tests and export.
  int sampleCount(int channel) const { return channels_[channel].size; }
  double latest(int channel) const;
  // The cursor's text at time t: t, then each shown channel's value there.
  QString readout(double t) const;
  // The largest |value| among a channel's samples with time in [t0, t1].
  double peakIn(int channel, double t0, double t1) const;

  // A vertical line at time t with a label (a settings change, a stage); the oldest go first.
  // Within kMarkerMerge_s of the newest marker the two are one: its label's line of the same
  // kind (the same first word: the eta of a setting stepped again) is replaced, another kind is
  // added under it, so that labels never print over each other.
  static constexpr double kMarkerMerge_s = 1.0;
  void addMarker(double t, const QString& label);
  int markerCount() const { return static_cast<int>(markers_.size()); }
  QString markerLabel(int i) const;
  // Right of its line, or left of it in the window's last quarter, where the edge would cut it.
  Qt::Alignment markerAlignment(int i) const;

  void setWindowSeconds(double seconds);
  // The cursor's read-out on or off (off for a screenshot: it follows the pointer, which is no
  // part of the picture).
  void setReadout(bool on);
  double windowSeconds() const { return window_s_; }
  void setChannelVisible(int channel, bool on);
  bool channelVisible(int channel) const;

  bool paused() const { return paused_; }
  void setPaused(bool paused);
  void togglePause() { setPaused(!paused_); }

  // Replots the visible range (the newest window in roll mode; the frozen view when paused).
  void refresh();
  // The samples in the visible time range, as CSV (time and one column per channel, taken
  // from the first channel's times; other channels at their nearest earlier sample).
  QString visibleRangeCsv() const;

  // Dropped points are never counted here: the ring just overwrites its oldest.
  static constexpr int kCapacity = 12000;  // 2 min at the 100 Hz propagation rate, by default
  // Another ring size (a reviewed run holds all its steps); forgets every sample.
  void setCapacity(int samples);
  // The window shown ends at t1 (a reviewed run's time slider), or, with no value, follows the
  // newest sample again. clear() returns to following.
  void showUntil(std::optional<double> t1);

 signals:
  void pausedChanged(bool paused);

 protected:
  bool eventFilter(QObject* object, QEvent* event) override;

 private:
  struct Channel {
    QString name;
    QwtPlotCurve* curve = nullptr;
    std::vector<double> t, v;  // rings of capacity_
    int head = 0, size = 0;    // next write slot, valid samples
  };
  void copyVisible(const Channel& c, double t0, double t1, QVector<double>& x, QVector<double>& y) const;

  struct Overlay {
    QString name;
    QwtPlotCurve* curve = nullptr;
    QVector<double> t, v;
  };
  std::vector<Channel> channels_;
  std::vector<Overlay> overlays_;
  bool rows_ = false;  // setRows(): a fixed left axis
  std::vector<QwtPlotMarker*> markers_;
  double window_s_ = 10.0;
  int capacity_ = kCapacity;
  std::optional<double> view_end_;  // the time slider's, else the newest sample's
  double newest_t_ = 0.0;
  bool paused_ = false;
  QwtPlotZoomer* zoomer_ = nullptr;
  QwtPlotPanner* panner_ = nullptr;
  QwtPlotPicker* picker_ = nullptr;
  QwtPlotTextLabel* pausedLabel_ = nullptr;
};

}  // namespace robian
