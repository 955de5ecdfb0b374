// The learning tab: what each learning iteration (§5: A, B, C, D every 100 ms) did, and what
// went into it, as the paper's interface exposed every parameter of the algorithm.
//   - the window's criterion (eq. 9) and the gradient's norm, per iteration;
//   - the cost against no control's: the guard's last window, replay's last minibatch;
//   - the step: eta as decayed (eq. 10) and the parameters' actual change;
//   - the parameters' history, per group: the weights into the hidden neurons and into the
//     outputs, the biases (2-norms), the time constants' least, mean and largest;
//   - the network's force inputs (eq. 5) and the errors injected for the learner (eq. 4);
//   - a timeline of events: rejected steps, clipped gradients, the guard's new best sets, reverts
//     and holds, the trip, replay's rejected steps.
// Fed live (the session's LearnSample and StepSample streams), by robian run's experiment in the
// window, and whole by a reviewed run (its learning.csv and trace.csv), with the scopes' slider.
#pragma once

#include <QString>
#include <QWidget>
#include <array>
#include <optional>
#include <utility>
#include <vector>

#include "runtime/trace.h"
#include "telemetry/telemetry.h"

class QComboBox;
class QLabel;

namespace robian {

class Scope;

class LearningPanel : public QWidget {
  Q_OBJECT

 public:
  explicit LearningPanel(QWidget* parent = nullptr);

  // A step sample at time t (its inputs and errors), and a learning iteration's record.
  void appendStep(const StepSample& s, double t);
  void appendLearn(const LearnSample& s, double t);
  void refresh();
  // Forgets everything shown (a session or an experiment that starts over).
  void clear();

  // A reviewed run: its trace's inputs and errors (none from a trace older than them) and its
  // learning record, whole; showUntil() follows the scopes' slider. endReview() empties it.
  void review(const Trace& trace, const std::vector<LearnSample>& learning);
  void endReview();
  void showUntil(double t1);

  // The time shown (s): the "Show" chooser's.
  void setWindowSeconds(double seconds);
  double windowSeconds() const;
  // Where the tab's shared time axis ends now (s).
  double axisEnd() const;

  // The tab's plots with their export names ("criterion", "gradient", ...).
  std::vector<std::pair<QString, Scope*>> plots() const;
  Scope* criterion() const { return criterion_; }  // the criterion and the gradient's norm
  Scope* ratios() const { return ratios_; }        // the guard's and replay's cost over none's
  Scope* step() const { return step_; }
  Scope* weights() const { return weights_; }
  Scope* timeConstants() const { return taus_; }
  Scope* inputs() const { return inputs_; }
  Scope* errors() const { return errors_; }
  Scope* events() const { return events_; }
  QLabel* summary() const { return summary_; }
  QComboBox* span() const { return span_; }

  // The timeline's rows, in order (row 1 first): each a channel of events().
  enum Event { kRejected, kClipped, kNewBest, kRevert, kHold, kTrip, kReplayRejected, kEventCount };
  // How many of each the panel has seen since the last clear().
  int eventCount(Event e) const { return counts_[e]; }

 private:
  std::array<Scope*, 8> all() const {
    return {criterion_, ratios_, step_, weights_, taus_, inputs_, errors_, events_};
  }
  void event(Event e, double t);
  void updateSummary();

  Scope *criterion_ = nullptr, *ratios_ = nullptr, *step_ = nullptr, *weights_ = nullptr, *taus_ = nullptr,
        *inputs_ = nullptr, *errors_ = nullptr, *events_ = nullptr;
  QLabel* summary_ = nullptr;
  QComboBox* span_ = nullptr;
  std::optional<LearnSample> last_;  // the previous record: an event is a count that grew
  std::array<int, kEventCount> counts_{};
  std::uint64_t iterations_ = 0, applied_ = 0, learning_ = 0;
  // The plots share one time axis: it ends at the newest sample of any, or at the slider's time.
  double newest_ = 0.0;
  std::optional<double> until_;
};

}  // namespace robian
