// The learning tab, the network view's read-out and the overlays, driven as a user would with
// QTest (under Xvfb in ctest): the tab follows the live session and the experiment, shows a
// reviewed run whole with the slider, marks the guard's events on its timeline; a reference's
// trace overlays the reviewed run dashed; bad files are refused, naming the file and the line.
#include <qwt_interval.h>
#include <QApplication>
#include <QDir>
#include <QFile>
#include <QImage>
#include <QLabel>
#include <QSettings>
#include <QSlider>
#include <QStatusBar>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QToolTip>
#include <QtTest/QtTest>
#include <cmath>

#include "app/workbench/experiment_panel.h"
#include "app/workbench/learning_panel.h"
#include "app/workbench/main_window.h"
#include "engine/tdbptt.h"
#include "runtime/references.h"
#include "runtime/trace.h"
#include "widgets/network_view.h"
#include "widgets/scope.h"

using robian::LearningPanel;
using robian::LearnSample;
using robian::MainWindow;

class LearningTabTest : public QObject {
  Q_OBJECT

  static robian::ExperimentConfig config() {
    auto c = robian::load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
    c.torso.sensor.force_noise_N = 0.0;
    c.stand_s = 0.5;
    c.learn_s = 10.0;  // the paper's schedule pushes from 6 s on
    c.steer_s = 2.0;
    return c;
  }
  // A run's directory as robian run --reference-traces writes it (trace, learning, references).
  static robian::ExperimentReport writeRun(const QString& dir) {
    QDir().mkpath(dir);
    robian::ExperimentOptions o;
    o.trace_csv = (dir + "/trace.csv").toStdString();
    o.learning_csv = (dir + "/learning.csv").toStdString();
    o.reference_traces = dir.toStdString();
    return robian::run_experiment(config(), o);
  }
  static void write(const QString& path, const QByteArray& text) {
    QFile f(path);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write(text);
  }

  QTemporaryDir settings_;

 private slots:
  void initTestCase() {
    QVERIFY(settings_.isValid());
    QSettings::setPath(QSettings::NativeFormat, QSettings::UserScope, settings_.path());
  }

  // Live: every iteration's step and parameters, and every step's inputs, reach the tab; what it
  // shows is the controller's.
  void theLearningTabFollowsTheLiveSession() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    w.showTab(7);
    QVERIFY(w.learning()->summary()->text().contains("No learning iteration yet"));
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.learning()->weights()->sampleCount(0) > 20, 20000);
    w.pause();
    QTest::qWait(100);  // the last records drained
    LearningPanel* l = w.learning();
    QVERIFY(l->inputs()->sampleCount(0) > 100);
    QVERIFY(l->criterion()->sampleCount(1) > 0);  // the paper's mode computes a gradient
    QCOMPARE(l->step()->latest(0), w.session().controller().current_eta());
    // The newest record's norms are the controller's parameters now (it is paused).
    const robian::Parameters p = w.session().controller().parameters();
    const auto& top = w.session().controller().config().spec.topology;
    QVERIFY(std::abs(l->weights()->latest(0) - p.weights().middleCols(top.inputs, top.hidden).norm()) < 1e-9);
    QVERIFY(std::abs(l->timeConstants()->latest(2) - p.tau().tail(top.driven()).maxCoeff()) < 1e-9);
    QVERIFY2(l->summary()->text().contains("iterations"), qPrintable(l->summary()->text()));
    // Every plot of the tab shares one time axis.
    const double end = l->step()->axisInterval(QwtAxis::XBottom).maxValue();
    for (robian::Scope* s : {l->criterion(), l->weights(), l->inputs(), l->events()})
      QCOMPARE(s->axisInterval(QwtAxis::XBottom).maxValue(), end);
    // A session that starts over starts the tab over.
    w.stop();
    QCOMPARE(l->weights()->sampleCount(0), 0);
  }

  // The timeline: an event is a count that grew (once, however much), a rejected step, a clipped
  // gradient; the summary counts them.
  void theGuardsEventsShowOnTheTimeline() {
    LearningPanel l;
    LearnSample s;
    s.flags = LearnSample::kLearning;
    s.guard_ratio = std::nan("");
    s.replay_ratio = std::nan("");
    double t = 5.0;
    auto next = [&](auto change) {
      ++s.iteration;
      s.outcome = static_cast<std::uint32_t>(robian::LearnOutcome::kApplied);
      s.flags = LearnSample::kLearning;
      change(s);
      l.appendLearn(s, t += 0.1);
    };
    next([](LearnSample&) {});
    next([](LearnSample& r) { r.guard_new_best = 1, r.guard_ratio = 0.6; });
    next([](LearnSample&) {});
    next([](LearnSample& r) { r.guard_reverts = 2; });  // two reverts between two records: one dot
    next([](LearnSample& r) {
      r.outcome = static_cast<std::uint32_t>(robian::LearnOutcome::kRejectedNonFinite);
    });
    next([](LearnSample& r) { r.flags |= LearnSample::kClipped; });
    next([](LearnSample& r) { r.trips = 1, r.guard_holds = 1, r.flags |= LearnSample::kHolding; });
    next([](LearnSample& r) { r.replay_rejected = 3, r.flags = LearnSample::kHolding; });  // still holding
    l.refresh();
    QCOMPARE(l.eventCount(LearningPanel::kNewBest), 1);
    QCOMPARE(l.eventCount(LearningPanel::kRevert), 1);
    QCOMPARE(l.eventCount(LearningPanel::kRejected), 1);
    QCOMPARE(l.eventCount(LearningPanel::kClipped), 1);
    QCOMPARE(l.eventCount(LearningPanel::kTrip), 1);
    QCOMPARE(l.eventCount(LearningPanel::kHold), 1);
    QCOMPARE(l.eventCount(LearningPanel::kReplayRejected), 1);
    // Each at its row, at its iteration's time.
    QCOMPARE(l.events()->sampleCount(LearningPanel::kRevert), 1);
    QCOMPARE(l.events()->latest(LearningPanel::kRevert), static_cast<double>(LearningPanel::kRevert) + 1.0);
    QCOMPARE(l.ratios()->sampleCount(0), 7);  // the guard's ratio once it judged a window
    const QString summary = l.summary()->text();
    QVERIFY2(summary.contains("8 iterations") && summary.contains("(7 learning)") &&
                 summary.contains("rejected 1") && summary.contains("2 reverts") &&
                 summary.contains("holding at neutral"),
             qPrintable(summary));
    l.clear();
    QCOMPARE(l.eventCount(LearningPanel::kRevert), 0);
    QCOMPARE(l.events()->sampleCount(LearningPanel::kRevert), 0);
  }

  // robian run's experiment in the window feeds the tab as it runs: every iteration of its
  // learning stage.
  void theExperimentInTheWindowFillsTheTab() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    w.showTab(7);
    QCOMPARE(w.runExperiment(), QString());
    QTRY_VERIFY_WITH_TIMEOUT(!w.experiment()->running(), 60000);
    QVERIFY(w.experiment()->hasReport());
    const auto iterations = (*w.experiment()->report())["learning"]["iterations"].get<int>();
    QCOMPARE(w.learning()->step()->sampleCount(0), iterations);
    QCOMPARE(w.learning()->inputs()->sampleCount(0), 1250);  // 0.5 + 10 + 2 s at 10 ms
    QVERIFY(w.learning()->summary()->text().contains(QString("%1 iterations").arg(iterations)));
  }

  // A reviewed run: its learning record and its trace's inputs whole in the tab, moved by the
  // scopes' slider; a bad learning.csv is refused, naming it and its line, with nothing changed.
  void aReviewedRunFillsTheTabAndFollowsTheSlider() {
    QTemporaryDir dir;
    const robian::ExperimentReport report = writeRun(dir.filePath("run"));
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    QCOMPARE(w.openRunFrom(dir.filePath("run")), QString());
    LearningPanel* l = w.learning();
    QCOMPARE(static_cast<std::uint64_t>(l->step()->sampleCount(0)), report.primary.iterations);
    QCOMPARE(l->inputs()->sampleCount(0), 1250);
    QCOMPARE(l->axisEnd(), w.forceScope()->axisInterval(QwtAxis::XBottom).maxValue());
    w.scopes()->reviewSlider()->setValue(0);
    QCOMPARE(l->axisEnd(), w.forceScope()->axisInterval(QwtAxis::XBottom).maxValue());
    QCOMPARE(l->axisEnd(), 10.0);  // the scopes' 10 s window over the run's first 10 s
    // Back to live: the tab empties.
    w.scopes()->endReview();
    QCOMPARE(l->step()->sampleCount(0), 0);

    // Refused, naming the file and the line; the review shown stays.
    QCOMPARE(w.openRunFrom(dir.filePath("run")), QString());
    QDir().mkpath(dir.filePath("bad"));
    QVERIFY(QFile::copy(dir.filePath("run/trace.csv"), dir.filePath("bad/trace.csv")));
    write(dir.filePath("bad/learning.csv"), QByteArray(robian::LearningWriter::kHeader) + "\n4.5,1,done\n");
    const QString error = w.openRunFrom(dir.filePath("bad"));
    QVERIFY2(error.contains("learning.csv") && error.contains("line 2"), qPrintable(error));
    QCOMPARE(static_cast<std::uint64_t>(l->step()->sampleCount(0)), report.primary.iterations);

    // A run from before the learning record and the inputs: its trace reviewed, the tab empty.
    QDir().mkpath(dir.filePath("old"));
    write(dir.filePath("old/trace.csv"), QByteArray(robian::TraceWriter::kHeaderWithoutInputs) +
                                             "\n0.0100,0,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0\n");
    QCOMPARE(w.openRunFrom(dir.filePath("old")), QString());
    QCOMPARE(w.forceScope()->sampleCount(0), 1);
    QCOMPARE(l->inputs()->sampleCount(0), 0);
    QCOMPARE(l->step()->sampleCount(0), 0);
  }

  // A sweep's point (runs/ID: report.json alone, as robian sweep runs them --no-trace) opens with
  // its report's table; the scopes and the tab stay as they were.
  void aSweepPointOpensWithItsReportAlone() {
    QTemporaryDir dir;
    QDir().mkpath(dir.filePath("runs/0007"));
    const robian::ExperimentReport report = robian::run_experiment(config(), {});
    write(dir.filePath("runs/0007/report.json"), QByteArray::fromStdString(report.to_json().dump(2)));
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    QCOMPARE(w.openRunFrom(dir.filePath("runs/0007")), QString());
    QCOMPARE(w.experiment()->table()->rowCount(), 4);
    QCOMPARE(w.experiment()->table()->item(0, 0)->text(), QString::number(report.none.rms[0], 'f', 3));
    QVERIFY(!w.scopes()->reviewing());
    QVERIFY(w.statusBar()->currentMessage().contains("no trace"));
  }

  // A reference's trace (robian run --reference-traces) over the reviewed run, dashed, with its
  // values in the read-out; at most three; bad files refused with nothing added.
  void aReferenceOverlaysTheReviewedRun() {
    QTemporaryDir dir;
    writeRun(dir.filePath("run"));
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    QCOMPARE(w.openRunFrom(dir.filePath("run")), QString());
    const QString reflex = QString::fromStdString(
        robian::reference_trace_path(dir.filePath("run").toStdString(), "reflex").string());
    QCOMPARE(w.overlayFrom(reflex), QString());
    robian::Scope* forces = w.forceScope();
    QCOMPARE(forces->overlayCount(), 3);
    QCOMPARE(forces->overlayName(0), QString("reflex F_X"));
    QCOMPARE(w.outputScope()->overlayName(2), QString("reflex target Z"));
    QVERIFY(forces->readout(11.0).contains("reflex F_Z: "));
    // Its steering stage on the run's own clock: the first overlaid time is the steering's start.
    const robian::Trace ref = robian::read_trace(reflex.toStdString());
    QCOMPARE(ref.rows.front().sample.time, 10.5);
    // Another run by its directory, named for it; a fourth refused.
    QCOMPARE(w.overlayFrom(dir.filePath("run")), QString());
    QCOMPARE(forces->overlayName(3), QString("run F_X"));
    QCOMPARE(w.overlayFrom(reflex), QString());
    QVERIFY(w.overlayFrom(reflex).contains("3 overlays already"));
    QCOMPARE(forces->overlayCount(), 9);
    w.scopes()->clearOverlays();
    QCOMPARE(forces->overlayCount(), 0);
    // Bad files: named, nothing added.
    write(dir.filePath("bad.csv"), QByteArray(robian::TraceWriter::kHeader) + "\n0.01,2,1\n");
    QVERIFY(w.overlayFrom(dir.filePath("bad.csv")).contains("bad.csv: line 2"));
    QVERIFY(w.overlayFrom(dir.filePath("missing.csv")).contains("missing.csv"));
    QDir().mkpath(dir.filePath("empty"));
    QVERIFY(w.overlayFrom(dir.filePath("empty")).contains("no trace.csv"));
    QCOMPARE(forces->overlayCount(), 0);
    // Exported with the rest of the scope.
    QCOMPARE(w.overlayFrom(reflex), QString());
    const QString png = dir.filePath("forces.png");
    QCOMPARE(w.exportPlotTo("forces", png, QSize(800, 500)), QString());
    QCOMPARE(QImage(png).size(), QSize(800, 500));
  }

  // The network view says a cell's value under the pointer.
  void theNetworkViewTellsACellsValue() {
    robian::NetworkView v;
    const robian::NetworkSpec spec;  // 6-5-3
    robian::Parameters p(spec.size());
    p.weights()(6, 12) = 0.375;  // h0 -> o1
    p.bias()[13] = -1.25;        // o2
    p.tau().setConstant(0.5);
    v.setParameters(spec, p);
    v.resize(560, 420);
    v.show();
    QVERIFY(QTest::qWaitForWindowExposed(&v));
    // Find the cells by scanning: the view's own layout, wherever its cells fall.
    QString weight, bias, tau;
    for (int y = 0; y < v.height(); y += 2)
      for (int x = 0; x < v.width(); x += 2) {
        const QString t = v.cellText(QPoint(x, y));
        if (t.startsWith("w h0 -> o1")) weight = t;
        if (t.startsWith("b o2")) bias = t;
        if (t.startsWith("T i0")) tau = t;
      }
    QCOMPARE(weight, QString("w h0 -> o1 = 0.375"));
    QCOMPARE(bias, QString("b o2 = -1.25"));
    QCOMPARE(tau, QString("T i0 = 0.5 s (an input's: unused)"));
    QCOMPARE(v.cellText(QPoint(2, 2)), QString());  // the margin
    QCOMPARE(v.cellText(QPoint(v.width() - 1, v.height() - 1)), QString());
  }

  // Every plot of the tab exports, as an image at the size asked and as CSV of its range.
  void theLearningPlotsExport() {
    QTemporaryDir dir;
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    QCOMPARE(w.openRunFrom((writeRun(dir.filePath("run")), dir.filePath("run"))), QString());
    for (const QString& name : w.plotNames()) {
      if (!name.startsWith("learning: ")) continue;
      const QString png = dir.filePath("plot.png");
      QCOMPARE(w.exportPlotTo(name, png, QSize(640, 400)), QString());
      QCOMPARE(QImage(png).size(), QSize(640, 400));
    }
    QVERIFY(w.plotNames().contains("learning: step"));
    const QString csv = dir.filePath("step.csv");
    QCOMPARE(w.exportPlotTo("learning: step", csv, QSize()), QString());
    QFile f(csv);
    QVERIFY(f.open(QIODevice::ReadOnly));
    const QByteArray text = f.readAll();
    QVERIFY2(text.startsWith("time,eta,|delta theta|\n"), text.left(80).constData());
    QVERIFY(text.count('\n') > 10);
  }
};

QTEST_MAIN(LearningTabTest)
#include "learning_tab_test.moc"
