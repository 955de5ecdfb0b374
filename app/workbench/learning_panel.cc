#include "app/workbench/learning_panel.h"

#include <qwt_interval.h>

#include <QColor>
#include <QComboBox>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QScrollArea>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>

#include "engine/tdbptt.h"
#include "widgets/scope.h"

namespace robian {
namespace {

const QColor kAxisColor[3] = {QColor(255, 90, 80), QColor(120, 200, 255), QColor(120, 240, 120)};
const char* kAxisName[3] = {"X", "Y", "Z"};
constexpr int kLearnCapacity = 12000;  // 20 min of iterations at 10 Hz
constexpr int kStepCapacity = 120000;  // 20 min of steps at 100 Hz

struct Span {
  const char* name;
  double seconds;
};
constexpr Span kSpans[] = {{"10 s", 10}, {"1 min", 60}, {"5 min", 300}, {"20 min", 1200}};

}  // namespace

LearningPanel::LearningPanel(QWidget* parent) : QWidget(parent) {
  criterion_ = new Scope("Window criterion (eq. 9) and gradient norm, per iteration", "");
  ratios_ = new Scope("Cost over no control's (guard window, replay batch)", "");
  step_ = new Scope("Step: eta (eq. 10, decayed) and the parameters' change", "");
  weights_ = new Scope("Parameters per group (2-norms)", "");
  taus_ = new Scope("Time constants T_j of the driven neurons", "s");
  inputs_ = new Scope("Network force inputs (eq. 5, network units)", "");
  errors_ = new Scope("Injected errors e_j (eq. 4)", "");
  events_ = new Scope("Events", "");
  criterion_->addChannel("criterion", QColor(255, 220, 90));
  criterion_->addChannel("|g| (before clipping)", QColor(255, 120, 255));
  ratios_->addChannel("guard window / none", QColor(120, 240, 120));
  ratios_->addChannel("replay batch / none", QColor(120, 200, 255));
  step_->addChannel("eta", QColor(255, 220, 90));
  step_->addChannel("|delta theta|", QColor(120, 200, 255));
  weights_->addChannel("|w| into hidden", QColor(255, 160, 80));
  weights_->addChannel("|w| into outputs", QColor(120, 240, 120));
  weights_->addChannel("|b|", QColor(200, 160, 255));
  taus_->addChannel("T min", QColor(120, 200, 255));
  taus_->addChannel("T mean", QColor(230, 230, 230));
  taus_->addChannel("T max", QColor(255, 160, 80));
  for (int a = 0; a < 3; ++a) {
    inputs_->addChannel(QString("input %1").arg(kAxisName[a]), kAxisColor[a]);
    errors_->addChannel(QString("e_%1").arg(kAxisName[a]), kAxisColor[a]);
  }
  const QStringList rows = {"rejected", "clipped", "new best", "revert", "hold", "trip", "replay rej."};
  const QColor eventColor[kEventCount] = {QColor(255, 80, 80),  QColor(255, 200, 0),  QColor(120, 240, 120),
                                          QColor(255, 140, 60), QColor(255, 80, 200), QColor(255, 40, 40),
                                          QColor(160, 160, 255)};
  for (int e = 0; e < kEventCount; ++e) {
    events_->addChannel(rows[e], eventColor[e]);
    events_->setChannelDots(e);
  }
  events_->setRows(rows);
  events_->insertLegend(nullptr);  // its rows are named on its axis
  for (Scope* scope : all())
    scope->setCapacity(scope == inputs_ || scope == errors_ ? kStepCapacity : kLearnCapacity);

  auto* layout = new QVBoxLayout(this);
  auto* head = new QHBoxLayout;
  summary_ = new QLabel;
  summary_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  summary_->setWordWrap(true);
  span_ = new QComboBox;
  for (const Span& s : kSpans) span_->addItem(s.name, s.seconds);
  span_->setCurrentIndex(1);
  span_->setToolTip("The time the learning tab's plots show");
  connect(span_, qOverload<int>(&QComboBox::currentIndexChanged), this,
          [this](int) { setWindowSeconds(span_->currentData().toDouble()); });
  head->addWidget(summary_, 1);
  head->addWidget(new QLabel("Show:"));
  head->addWidget(span_);
  layout->addLayout(head);
  // In a scroll area: on a small screen the eight plots scroll rather than hold the window's
  // size up.
  auto* plots = new QWidget;
  auto* grid = new QGridLayout(plots);
  grid->setContentsMargins(0, 0, 0, 0);
  const std::array<Scope*, 8> scopes = all();
  for (int i = 0; i < 8; ++i) {
    scopes[i]->setMinimumSize(240, 150);  // four rows fit the window's default height
    if (i < 6) scopes[i]->setAxisTitle(QwtAxis::XBottom, QString());  // one time axis: named once, below
    grid->addWidget(scopes[i], i / 2, i % 2);
  }
  for (int row = 0; row < 4; ++row) grid->setRowStretch(row, 1);
  auto* scroll = new QScrollArea;
  scroll->setWidget(plots);
  scroll->setWidgetResizable(true);
  scroll->setFrameShape(QFrame::NoFrame);
  layout->addWidget(scroll, 1);
  setWindowSeconds(span_->currentData().toDouble());
  updateSummary();
}

void LearningPanel::appendStep(const StepSample& s, double t) {
  for (int a = 0; a < 3; ++a) {
    inputs_->append(a, t, s.input[a]);
    errors_->append(a, t, s.error[a]);
  }
  newest_ = std::max(newest_, t);
}

void LearningPanel::event(Event e, double t) {
  events_->append(e, t, static_cast<double>(e) + 1.0);
  ++counts_[e];
}

void LearningPanel::appendLearn(const LearnSample& s, double t) {
  ++iterations_;
  if (s.flags & LearnSample::kLearning) ++learning_;
  const bool computed = s.outcome == static_cast<std::uint32_t>(LearnOutcome::kApplied) ||
                        s.outcome == static_cast<std::uint32_t>(LearnOutcome::kRejectedNonFinite);
  if (s.outcome == static_cast<std::uint32_t>(LearnOutcome::kApplied)) ++applied_;
  // A criterion and a gradient only where the iteration computed them (not a short history, nor
  // replay alone).
  if (computed && (s.loss != 0.0 || s.grad_norm != 0.0)) {
    criterion_->append(0, t, s.loss);
    criterion_->append(1, t, s.grad_norm);
  }
  if (std::isfinite(s.guard_ratio)) ratios_->append(0, t, s.guard_ratio);
  if (std::isfinite(s.replay_ratio)) ratios_->append(1, t, s.replay_ratio);
  newest_ = std::max(newest_, t);
  step_->append(0, t, s.eta);
  step_->append(1, t, s.step_norm);
  weights_->append(0, t, s.w_hidden);
  weights_->append(1, t, s.w_output);
  weights_->append(2, t, s.bias);
  taus_->append(0, t, s.tau_min);
  taus_->append(1, t, s.tau_mean);
  taus_->append(2, t, s.tau_max);
  if (s.outcome == static_cast<std::uint32_t>(LearnOutcome::kRejectedNonFinite)) event(kRejected, t);
  if (s.flags & LearnSample::kClipped) event(kClipped, t);
  // The counts are running totals: any increase since the record before is an event (or more).
  const LearnSample before = last_.value_or(LearnSample{});
  if (s.guard_new_best > before.guard_new_best) event(kNewBest, t);
  if (s.guard_reverts > before.guard_reverts) event(kRevert, t);
  if (s.guard_holds > before.guard_holds) event(kHold, t);
  if (s.trips > before.trips) event(kTrip, t);
  if (s.replay_rejected > before.replay_rejected) event(kReplayRejected, t);
  last_ = s;
}

void LearningPanel::updateSummary() {
  if (!last_) {
    summary_->setText("No learning iteration yet: the learning task's records come here as it runs.");
    return;
  }
  const LearnSample& s = *last_;
  QString text = QString("<b>%1 iterations</b> (%2 learning), %3 applied; parameter set %4")
                     .arg(iterations_)
                     .arg(learning_)
                     .arg(applied_)
                     .arg(s.version);
  text += QString("; rejected %1, clipped %2").arg(counts_[kRejected]).arg(counts_[kClipped]);
  text += QString("; guard: %1 new best, %2 reverts, %3 holds")
              .arg(s.guard_new_best)
              .arg(s.guard_reverts)
              .arg(s.guard_holds);
  if (std::isfinite(s.guard_ratio))
    text += QString(" (last window %1 of none)").arg(s.guard_ratio, 0, 'f', 2);
  text += QString("; trips %1").arg(s.trips);
  if (s.replay_accepted + s.replay_rejected > 0)
    text +=
        QString("; replay %1 accepted, %2 rejected").arg(s.replay_accepted).arg(s.replay_rejected) +
        (std::isfinite(s.replay_ratio) ? QString(" (last batch %1 of none)").arg(s.replay_ratio, 0, 'f', 2)
                                       : QString());
  if (s.flags & LearnSample::kHolding) text += "; <b>holding at neutral</b>";
  if (learning_ > 0 && criterion_->sampleCount(0) == 0)
    text += "; no on-line gradient (replay alone: its minibatch's cost is beside the guard's)";
  summary_->setText(text);
}

void LearningPanel::refresh() {
  const double t1 = until_.value_or(std::max(newest_, windowSeconds()));
  for (Scope* scope : all()) scope->showUntil(t1);
  updateSummary();
}

void LearningPanel::clear() {
  for (Scope* scope : all()) scope->clear();
  last_.reset();
  counts_ = {};
  iterations_ = applied_ = learning_ = 0;
  newest_ = 0.0;
  until_.reset();
  updateSummary();
}

void LearningPanel::review(const Trace& trace, const std::vector<LearnSample>& learning) {
  const int steps = static_cast<int>(trace.rows.size()), iterations = static_cast<int>(learning.size());
  for (Scope* scope : all())
    scope->setCapacity(scope == inputs_ || scope == errors_ ? std::max(kStepCapacity, steps)
                                                            : std::max(kLearnCapacity, iterations));
  clear();
  if (trace.inputs)
    for (const TraceRow& row : trace.rows) appendStep(row.sample, row.sample.time);
  for (const LearnSample& s : learning) appendLearn(s, s.time);
  until_ = newest_;  // the run's end, until the slider says otherwise
  refresh();
}

void LearningPanel::endReview() {
  for (Scope* scope : all())
    scope->setCapacity(scope == inputs_ || scope == errors_ ? kStepCapacity : kLearnCapacity);
  clear();
}

void LearningPanel::showUntil(double t1) {
  until_ = t1;
  refresh();
}

void LearningPanel::setWindowSeconds(double seconds) {
  for (Scope* scope : all()) scope->setWindowSeconds(seconds);
  refresh();
}

double LearningPanel::windowSeconds() const { return criterion_->windowSeconds(); }
double LearningPanel::axisEnd() const { return criterion_->axisInterval(QwtAxis::XBottom).maxValue(); }

std::vector<std::pair<QString, Scope*>> LearningPanel::plots() const {
  return {{"criterion", criterion_}, {"cost ratios", ratios_}, {"step", step_},     {"parameters", weights_},
          {"time constants", taus_}, {"inputs", inputs_},      {"errors", errors_}, {"events", events_}};
}

}  // namespace robian
