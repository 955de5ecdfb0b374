// The workbench's plots driven as a user would with QTest (under Xvfb in ctest): markers that
// never print over each other, an empty scope's scale, a screenshot without the read-out, pause on
// zoom and resume, the learning curve in the learning stage and its windows, the network view's
// held scale.
#include <qwt_interval.h>
#include <qwt_text.h>
#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFile>
#include <QGroupBox>
#include <QImage>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSet>
#include <QSettings>
#include <QSlider>
#include <QSpinBox>
#include <QStatusBar>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QtTest/QtTest>
#include <thread>

#include "app/workbench/experiment_panel.h"
#include "app/workbench/main_window.h"
#include "app/workbench/references_panel.h"
#include "engine/network_file.h"
#include "plant/link/board_server.h"
#include "plant/link/link_plant.h"
#include "runtime/trace.h"
#include "tests/plant/link/board_thread.h"
#include "tests/widgets/workbench_fixture.h"
#include "widgets/learning_curve.h"
#include "widgets/network_view.h"
#include "widgets/robot_view.h"
#include "widgets/scope.h"
#include "widgets/timing_lanes.h"

using robian::MainWindow;

class PlotsTest : public QObject {
  Q_OBJECT

  static robian::ExperimentConfig config() { return robian::testing::workbench_config(); }
  static void runFor(int ms) { robian::testing::run_for(ms); }
  QTemporaryDir settings_;  // the window's settings (recent networks) go here, never into the user's own

 private slots:
  void initTestCase() { QVERIFY(robian::testing::use_settings_in(settings_)); }
  // Markers close in time are one, so that their labels never print over each other: a setting
  // stepped again replaces its line, another kind of marker adds a line under it.
  void markersCloseInTimeShareOneLabel() {
    MainWindow w(config());
    robian::Scope* scope = w.forceScope();
    scope->addMarker(10.0, "W_T 50, eta 0.01");
    scope->addMarker(10.2, "W_T 50, eta 0.011");
    QCOMPARE(scope->markerCount(), 1);
    QCOMPARE(scope->markerLabel(0), QString("W_T 50, eta 0.011"));
    scope->addMarker(10.4, "learning on");
    QCOMPARE(scope->markerCount(), 1);
    QCOMPARE(scope->markerLabel(0), QString("W_T 50, eta 0.011\nlearning on"));
    scope->addMarker(12.0, "frozen: steering");
    QCOMPARE(scope->markerCount(), 2);
    // A label near the window's right edge goes left of its line, where the edge cannot cut it.
    scope->append(0, 12.5, 0.0);
    scope->refresh();  // the window: 2.5 .. 12.5 s
    QVERIFY(scope->markerAlignment(0) & Qt::AlignRight);
    QVERIFY(scope->markerAlignment(1) & Qt::AlignLeft);
  }

  // An empty plot shows -1..1, not the autoscaler's 0..1000 of no data; with samples it scales
  // to them again.
  void anEmptyScopeIsNotScaledToAThousand() {
    MainWindow w(config());
    robian::Scope* scope = w.outputScope();
    scope->refresh();
    QCOMPARE(scope->axisInterval(QwtAxis::YLeft).maxValue(), 1.0);
    for (int i = 0; i < 100; ++i) scope->append(0, 0.01 * i, 0.05);
    scope->refresh();
    QVERIFY(scope->axisInterval(QwtAxis::YLeft).maxValue() < 0.5);
  }

  // The Network tab fits the window at its default size, legend included, and holds its colour
  // scale: a uniform change of the weights shows as a change of colour.
  void theNetworkViewHoldsItsScaleAndFitsTheWindow() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    w.showTab(3);
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    auto* view = w.findChild<robian::NetworkView*>();
    QVERIFY(view);
    QVERIFY2(view->contentBottom() <= view->height(),
             qPrintable(QString("%1 > %2").arg(view->contentBottom()).arg(view->height())));
    const auto& spec = w.session().controller().config().spec;
    robian::Parameters p = view->parameters();
    const double scale = view->weightScale(), largest = p.weights().cwiseAbs().maxCoeff();
    QVERIFY(scale >= largest);
    p.weights() *= 0.5;
    view->setParameters(spec, p);
    QCOMPARE(view->weightScale(), scale);  // held: the halved weights are paler
    p.weights() *= 4.0;
    view->setParameters(spec, p);
    QVERIFY(view->weightScale() >= 2.0 * largest);  // stepped up past the new largest
    view->resetScales();
    p.weights() *= 0.1;
    view->setParameters(spec, p);
    QVERIFY(view->weightScale() < scale);  // a new network fits again
  }

  // A screenshot turns the scopes' cursor read-outs off (--screenshot): with the pointer over a
  // plot the read-out box is drawn, and without it the picture has none.
  void aScopeWithoutItsReadOutDrawsNoReadOut() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    robian::Scope* scope = w.forceScope();
    QWidget* canvas = scope->canvas();
    QTest::mouseMove(canvas, canvas->rect().center());
    QTest::qWait(100);
    const QImage with = scope->grab().toImage();
    scope->setReadout(false);
    QTest::qWait(100);
    const QImage without = scope->grab().toImage();
    QVERIFY(with != without);
    scope->setReadout(true);
    QTest::mouseMove(canvas, canvas->rect().center() + QPoint(1, 1));
    QTest::qWait(100);
    QVERIFY(scope->grab().toImage() != without);  // back on
  }

  void theLearningCurveFillsDuringTheLearningStageWithTheReferencesUnderIt() {
    auto c = robian::load_experiment(ROBIAN_RESOURCES "/experiments/improved.json");
    c.stand_s = 0.3;
    c.learn_s = 9.0;  // the schedule's first push comes at 6 s
    c.steer_s = 2.0;
    c.learning_curve_window_s = 3.0;
    MainWindow w(c);
    w.setPromptOnClose(false);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QCOMPARE(w.session().controller().config().error_mode, robian::ErrorMode::kClosedLoop);
    w.references()->compute();
    w.runLiveStages();
    QTRY_COMPARE_WITH_TIMEOUT(w.stage(), robian::Stage::kSteer, 20000);
    // The status line counts the oscillation watch's probes and trips (improved.json has it on).
    QTRY_VERIFY_WITH_TIMEOUT(
        [&] {
          for (const QLabel* label : w.findChildren<QLabel*>())
            if (label->text().contains(QRegularExpression("watch: \\d+ probes, \\d+ trips"))) return true;
          return false;
        }(),
        5000);
    QVERIFY2(w.learningCurve()->windowEnds().size() >= 2,
             qPrintable(QString::number(w.learningCurve()->windowEnds().size())));
    QCOMPARE(w.learningCurve()->windowEnds().front(), 3.0);
    QTRY_VERIFY_WITH_TIMEOUT(!w.references()->pending(), 60000);
    QVERIFY2(w.learningCurve()->hasReferences(), qPrintable(w.references()->table()->text()));
    // The figure (its arithmetic: theLearningCurveClosesWindowsAndIgnoresBadTimes) shows in the
    // title exactly when there is one: windows with pushes where the reflex removed something.
    const bool shown = w.learningCurve()->title().text().contains("higher is better");
    QCOMPARE(shown, std::isfinite(w.learningCurve()->fractionOfReflexReduction(0)));
    w.learningCurveAxis()->setCurrentIndex(2);
    QCOMPARE(w.learningCurve()->axis(), 2);
    w.showTab(4);
    w.pause();
  }

  void theLearningCurveClosesWindowsAndIgnoresBadTimes() {
    robian::LearningCurve curve;
    curve.setWindowSeconds(2.0);
    for (int i = 0; i < 500; ++i) curve.addSample(i * 0.01, {1.0, 2.0, 0.0});  // up to 4.99 s
    curve.addSample(std::nan(""), {100.0, 100.0, 100.0});
    curve.addSample(-1.0, {100.0, 100.0, 100.0});
    QCOMPARE(curve.windowEnds().size(), std::size_t{2});
    QCOMPARE(curve.windowRms()[1][1], 2.0);
    QVERIFY(!std::isfinite(curve.fractionOfReflexReduction(0)));
    robian::ReferenceCurves refs;
    refs.t = {2.0, 4.0};
    // X: none 4 N, the reflex 2 N (a 50 % reduction), learned 1 N (75 %): 1.5 of the reflex's.
    for (int a = 0; a < 3; ++a) {
      refs.none[a] = {4.0, 4.0};
      refs.reflex[a] = refs.oracle[a] = {2.0, 2.0};
    }
    curve.setReferences(refs);
    QCOMPARE(curve.fractionOfReflexReduction(0), 1.5);
    // Y: learned 2 N, as the reflex: 1; Z: learned 0 N against none 4 N: 2.
    QCOMPARE(curve.fractionOfReflexReduction(1), 1.0);
    QCOMPARE(curve.fractionOfReflexReduction(2), 2.0);
    // Quiet windows (none at the noise) count for nothing, and a reflex worse than none gives no ratio.
    refs.none[0] = {0.05, 0.05};
    curve.setReferences(refs);
    QVERIFY(!std::isfinite(curve.fractionOfReflexReduction(0)));
    refs.none[0] = {1.0, 1.0};
    curve.setReferences(refs);
    QVERIFY(!std::isfinite(curve.fractionOfReflexReduction(0)));
    curve.restart();
    QVERIFY(curve.windowEnds().empty());
    QVERIFY(curve.hasReferences());
  }

  void scopesPauseOnZoomAndResumeOnDoubleClick() {
    robian::Scope scope("test", "N");
    scope.addChannel("a", Qt::red);
    scope.setWindowSeconds(5.0);
    for (int i = 0; i < 500; ++i) scope.append(0, i * 0.01, std::sin(i * 0.05));
    scope.resize(400, 300);
    scope.show();
    QVERIFY(QTest::qWaitForWindowExposed(&scope));
    scope.refresh();
    QVERIFY(!scope.paused());
    QWidget* canvas = scope.canvas();
    QTest::mousePress(canvas, Qt::LeftButton, {}, QPoint(100, 100));
    QTest::mouseMove(canvas, QPoint(200, 180));
    QTest::mouseRelease(canvas, Qt::LeftButton, {}, QPoint(200, 180));
    QVERIFY(scope.paused());
    const auto frozen = scope.axisInterval(QwtAxis::XBottom);
    for (int i = 500; i < 800; ++i) scope.append(0, i * 0.01, 0.0);
    scope.refresh();
    QCOMPARE(scope.axisInterval(QwtAxis::XBottom).maxValue(), frozen.maxValue());  // the view stays
    QTest::mouseDClick(canvas, Qt::LeftButton, {}, QPoint(150, 150));
    QVERIFY(!scope.paused());
    QCOMPARE(scope.axisInterval(QwtAxis::XBottom).maxValue(), 7.99);  // back to the newest window
    scope.setChannelVisible(0, false);
    QVERIFY(!scope.channelVisible(0));
    // The ring is bounded.
    for (int i = 0; i < 3 * robian::Scope::kCapacity; ++i) scope.append(0, 8.0 + i * 0.01, 1.0);
    QCOMPARE(scope.sampleCount(0), robian::Scope::kCapacity);
  }
};

QTEST_MAIN(PlotsTest)
#include "plots_test.moc"
