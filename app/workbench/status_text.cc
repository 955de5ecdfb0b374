#include "app/workbench/status_text.h"

#include <cmath>

#include "runtime/stages.h"

namespace robian {

StatusTexts status_texts(const WorkbenchModel& model, double loop_rate) {
  StatusTexts out;
  const EngineSession& session = model.session();
  const BalanceController& controller = session.controller();
  const auto& counters = controller.counters();
  const QString learning = controller.learning() ? "learning" : "frozen (steering)";
  QString stage;
  const double now_t = model.experiment_time(session.plant_time());
  const StagePlan plan(model.config());
  const Stage shown = model.shown_stage();
  if (shown == Stage::kStand)
    stage = QString("<br>experiment: stand %1 / %2 s").arg(now_t, 0, 'f', 1).arg(plan.length(Stage::kStand));
  if (shown == Stage::kLearn)
    stage = QString("<br>experiment: learning %1 / %2 s")
                .arg(now_t - plan.start(Stage::kLearn), 0, 'f', 1)
                .arg(plan.length(Stage::kLearn));
  if (shown == Stage::kSteer) stage = "<br>experiment: steering, network frozen";
  out.stage = QString("<b>%1</b>, %2%3").arg(session.running() ? "running" : "stopped", learning, stage);
  // eta as set, and the step it has decayed to (learning.eta_decay_s) once they differ.
  QString eta = QString::number(controller.effective_eta());
  if (controller.current_eta() != controller.effective_eta())
    eta += QString(" (decayed to %1)").arg(controller.current_eta(), 0, 'g', 3);
  QString text =
      QString("t = %1 s   P: %2 Hz   W_T %3, eta %4   updates %5   deadline misses %6   dropped telemetry %7")
          .arg(session.plant_time(), 0, 'f', 1)
          .arg(loop_rate, 0, 'f', 0)
          .arg(controller.effective_window())
          .arg(eta)
          .arg(counters.applied.load())
          .arg(model.timing().total_deadline_misses())
          .arg(model.lost_telemetry());
  if (const std::optional<LinkReport> link = session.plant().link_report())
    text += "   " + QString::fromStdString(link->status);
  if (controller.config().guard_window_s > 0) {
    const double ratio = counters.guard_last_ratio.load();  // NaN before the first judged window
    text += QString("   guard: %1 windows, %2 reverts, %3 holds, %4")
                .arg(counters.guard_windows.load())
                .arg(counters.guard_reverts.load())
                .arg(counters.guard_holds.load())
                .arg(std::isfinite(ratio) ? QString("last %1 of none").arg(ratio, 0, 'f', 2)
                                          : QString("no window judged yet"));
    if (controller.config().retry_s > 0) text += QString(", %1 retries").arg(counters.guard_retries.load());
  }
  if (controller.config().oscillation_s > 0)  // the oscillation watch (docs/experiment.md, "Guards")
    text += QString("   watch: %1 probes, %2 trips")
                .arg(counters.oscillation_probes.load())
                .arg(counters.oscillation_trips.load());
  if (controller.config().fall_trip) text += QString("   fall trips: %1").arg(counters.fall_trips.load());
  // Replay's counters (docs/experiment.md, "Replay"): in the status bar and the learning curve tab.
  QString learningInfo = QString("learning: %1 updates").arg(counters.applied.load());
  if (const auto& replay = controller.config().replay) {
    QString replayText =
        QString(
            "replay: %1 steps accepted, %2 rejected, %3 deadline stops; episodes stored X %4, Y %5, Z %6, "
            "quiet %7; %8")
            .arg(counters.replay_accepted.load())
            .arg(counters.replay_rejected.load())
            .arg(counters.replay_deadline_stops.load())
            .arg(counters.replay_stored[0].load())
            .arg(counters.replay_stored[1].load())
            .arg(counters.replay_stored[2].load())
            .arg(counters.replay_stored[3].load())
            .arg(std::isfinite(counters.replay_batch_ratio.load())
                     ? QString("last minibatch's imagined cost %1, %2 of no control's")
                           .arg(counters.replay_batch_cost.load(), 0, 'g', 3)
                           .arg(counters.replay_batch_ratio.load(), 0, 'f', 2)
                     : QString("no minibatch yet"));
    if (replay->acceptance)
      replayText += QString(", held-out %1").arg(counters.replay_holdout_cost.load(), 0, 'g', 3);
    text += QString("   replay %1 / %2 rejected, episodes %3 / %4 / %5")  // compact: the tab has the rest
                .arg(counters.replay_accepted.load())
                .arg(counters.replay_rejected.load())
                .arg(counters.replay_stored[0].load())
                .arg(counters.replay_stored[1].load())
                .arg(counters.replay_stored[2].load());
    learningInfo += "; " + replayText + QString("; step %1").arg(counters.replay_eta.load(), 0, 'g', 3);
  }
  out.learning = learningInfo;
  for (const auto& w : session.warnings()) text += "   warning: " + QString::fromStdString(w);
  out.status = text;
  return out;
}

}  // namespace robian
