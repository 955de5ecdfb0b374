// The workbench driven as a user would, with QTest (under Xvfb in ctest): start and stop,
// parameters reaching the engine, plots receiving data, a push showing on the force plot, the
// references, the link, the experiment, and bad input. The plots themselves (scopes, learning curve, network
// view): plots_test.cc. Its files (networks,
// recordings, exports, experiment files, reviewed runs) and the setup: workbench_files_test.cc.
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

class WorkbenchTest : public QObject {
  Q_OBJECT

  static robian::ExperimentConfig config() { return robian::testing::workbench_config(); }
  static void runFor(int ms) { robian::testing::run_for(ms); }
  QTemporaryDir settings_;  // the window's settings (recent networks) go here, never into the user's own

 private slots:
  void initTestCase() { QVERIFY(robian::testing::use_settings_in(settings_)); }
  void theReferencesTableShowsNoneReflexAndOracle() {
    auto c = config();
    c.learn_s = 30.0;  // the reflex is fitted on a shorter learning stage: a quicker test
    c.steer_s = 20.0;
    MainWindow w(c);
    w.setPromptOnClose(false);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QVERIFY(w.references()->table()->text().contains("not computed"));
    // The panels under the references keep their place when the table fills (it moved them
    // about 60 px before: the table took its rows only then).
    QWidget* below = w.setup().hidden;
    const int y = below->mapTo(&w, QPoint(0, 0)).y();
    w.references()->compute();
    QVERIFY(w.references()->pending());
    QTRY_VERIFY_WITH_TIMEOUT(!w.references()->pending(), 60000);
    const QString table = w.references()->table()->text();
    QVERIFY2(table.contains(" %</td>"), qPrintable(table));
    QTest::qWait(50);  // (the layout settles)
    QCOMPARE(below->mapTo(&w, QPoint(0, 0)).y(), y);
    QVERIFY2(table.contains("<td>none</td>") && table.contains("<td>reflex</td>") &&
                 table.contains("<td>oracle</td>"),
             qPrintable(table));
    QVERIFY(!w.references()->pending());
  }

  void startsStopsAndPlotsReceiveData() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QVERIFY(!w.session().running());
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.forceScope()->sampleCount(0) > 50, 10000);
    QVERIFY(w.session().running());
    QVERIFY(w.outputScope()->sampleCount(0) > 0);
    QVERIFY(w.costScope()->sampleCount(0) > 0);
    QTRY_VERIFY_WITH_TIMEOUT(w.timingLanes()->eventCount() > 50, 10000);
    w.pause();
    QVERIFY(!w.session().running());
    const double t = w.session().plant_time();
    w.stop();
    QVERIFY(!w.session().running());
    QCOMPARE(w.session().plant_time(), 0.0);
    QVERIFY(t > 0.0);
    // After a stop the plots keep being fed from the new session.
    const int before = w.forceScope()->sampleCount(0);
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.forceScope()->sampleCount(0) > before + 20, 10000);
    w.pause();
  }

  void learningParametersReachTheEngineWhileItRuns() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.session().controller().counters().applied.load() > 2, 10000);
    const auto propagations = w.session().controller().counters().propagations.load();
    w.windowBox()->setValue(25);
    w.etaBox()->setValue(0.004);
    QTRY_COMPARE_WITH_TIMEOUT(w.session().controller().effective_window(), 25, 5000);
    QTRY_COMPARE_WITH_TIMEOUT(w.session().controller().effective_eta(), 0.004, 5000);
    QVERIFY(w.session().running());  // never stopped
    QVERIFY(w.session().controller().counters().propagations.load() > propagations);
    // The status bar shows what the learner uses.
    QTRY_VERIFY_WITH_TIMEOUT(w.statusText()->text().contains("W_T 25"), 5000);
    w.pause();
  }

  void invalidValuesCannotBeEntered() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.windowBox()->setValue(0);
    QCOMPARE(w.windowBox()->value(), 1);  // clamped by the box's range
    w.windowBox()->setValue(100000);
    QCOMPARE(w.windowBox()->value(), w.session().controller().config().max_window);
    w.etaBox()->setValue(-1.0);
    QVERIFY(w.etaBox()->value() > 0.0);
    QVERIFY(w.parameterMessage()->text().isEmpty());
  }

  // A wheel passing over a box changes nothing until the box has the focus; eta steps by about a
  // tenth of itself, whatever its size.
  void theWheelChangesOnlyABoxThatHasTheFocus() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    w.activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(&w));
    QDoubleSpinBox* eta = w.etaBox();
    eta->setValue(0.001);
    auto wheel = [](QWidget* target) {
      const QPointF at(target->width() / 2.0, target->height() / 2.0);
      QWheelEvent e(at, target->mapToGlobal(at), QPoint(), QPoint(0, 120), Qt::NoButton, Qt::NoModifier,
                    Qt::NoScrollPhase, false);
      QApplication::sendEvent(target, &e);
    };
    w.plantChooser()->clearFocus();
    eta->clearFocus();
    wheel(eta);
    QCOMPARE(eta->value(), 0.001);
    const int plant = w.plantChooser()->currentIndex();
    wheel(w.plantChooser());
    QCOMPARE(w.plantChooser()->currentIndex(), plant);
    eta->setFocus();
    QTRY_VERIFY(eta->hasFocus());
    wheel(eta);
    QVERIFY(eta->value() > 0.001);
    QVERIFY(eta->value() <= 0.0011 + 1e-12);  // +10 % at most, not the old fixed +0.0005 (+50 %)
  }

  // Before the first judged window and the first minibatch the status says so, not "nan".
  void nothingJudgedYetIsSaidInWords() {
    MainWindow w(robian::load_experiment(ROBIAN_RESOURCES "/experiments/improved.json"));
    w.setPromptOnClose(false);
    QString all;
    for (const QLabel* label : w.findChildren<QLabel*>()) all += label->text() + "\n";
    QVERIFY2(!all.contains("nan", Qt::CaseInsensitive), qPrintable(all));
    QVERIFY2(all.contains("no window judged yet"), qPrintable(all));
    QVERIFY2(all.contains("no minibatch yet"), qPrintable(all));
  }

  void aPushShowsOnTheForcePlot() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    w.session().set_scheduled_pushes(false);
    // Still masses (a network whose outputs are all 0, learning off): the force on Z is then the
    // push's alone, not mixed with the Table III network's own oscillation (tens of N on this
    // torso), against whose peak the push failed to stand out 5 N in 1 of 5 runs of load_runs.sh.
    robian::Parameters still = w.session().controller().parameters();
    still.weights().setZero();
    still.bias().setZero();
    w.session().controller().set_learning(false);
    w.session().controller().replace_parameters(still);
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.session().plant_time() > 0.5, 10000);
    runFor(300);
    QVERIFY(w.session().controller().parameters() == still);
    const double quiet_from = w.session().plant_time() - 0.3;
    const double before = w.forceScope()->peakIn(2, quiet_from, 1e9);
    w.push(2, +1);  // +Z, 15 N for 0.3 s
    QTRY_VERIFY_WITH_TIMEOUT(w.externalScope()->peakIn(2, quiet_from, 1e9) > 14.0, 10000);
    QTRY_VERIFY_WITH_TIMEOUT(w.forceScope()->peakIn(2, quiet_from, 1e9) > before + 5.0, 10000);
    w.pause();
  }

  // Stop starts over at time 0, and so do the plots: the window follows the new run at once,
  // not the earlier run's newest time.
  void stopStartsThePlotsOverWithTheRun() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.forceScope()->sampleCount(0) > 150, 10000);  // past 1.5 s
    w.stop();
    QCOMPARE(w.forceScope()->sampleCount(0), 0);
    QCOMPARE(w.forceScope()->markerCount(), 0);
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.forceScope()->sampleCount(0) > 20, 10000);
    const double x0 = w.forceScope()->axisInterval(QwtAxis::XBottom).minValue();
    QCOMPARE(x0, 0.0);  // the new run's first window, 0 to 10 s
    w.pause();
  }

  void replayShowsInTheLearningTabAndAnotherModeLeavesItOut() {
    auto c = robian::load_experiment(ROBIAN_RESOURCES "/experiments/improved.json");
    MainWindow w(c);
    w.setPromptOnClose(false);
    QVERIFY(w.session().controller().config().replay.has_value());
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.learningText()->text().contains("replay:"), 5000);
    QVERIFY2(w.learningText()->text().contains("episodes stored X"), qPrintable(w.learningText()->text()));
    w.pause();
    w.setup().errorMode->setCurrentText("paper");
    QCOMPARE(w.applySetup(), QString());
    QVERIFY(!w.session().controller().config().replay.has_value());
    QTRY_VERIFY_WITH_TIMEOUT(!w.learningText()->text().contains("replay:"), 5000);
  }

  // File > Open run: a run's directory, its trace whole in the scopes with a time slider, its
  // learning stage in the learning curve, its report's table in the Experiment tab; bad runs
  // refused naming the file, with nothing changed.
  // The robot view follows the live run: the newest step's masses, targets, push and force.
  void theRobotViewShowsTheNewestStep() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    w.showTab(6);
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.robot()->sample().time > 0.5, 10000);
    w.push(0, +1);
    QTRY_VERIFY_WITH_TIMEOUT(w.robot()->sample().external[0] > 1.0, 5000);  // the push, in view
    w.pause();
    runFor(100);
    QCOMPARE(w.robot()->sample().position[0], w.outputScope()->latest(1));  // position X, as the scope has it
    QCOMPARE(w.robot()->sample().force[0], w.forceScope()->latest(0));
  }

  // The biped is a plant choice: Apply puts the trunk on its legs, the robot view draws them with
  // the soles bearing and the CoP, a fall shows, and Stand up stands it again.
  void theBipedIsAPlantChoiceStandingInTheRobotView() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    w.showTab(6);
    auto* standUp = [&] {
      for (auto* b : w.findChildren<QPushButton*>())
        if (b->text() == "Stand up") return b;
      return static_cast<QPushButton*>(nullptr);
    }();
    QVERIFY(standUp);
    QVERIFY(!w.robot()->legs());
    QVERIFY(!standUp->isEnabled());  // the trunk bolted down cannot fall
    w.plantChooser()->setCurrentIndex(2);
    QCOMPARE(w.applySetup(), QString());
    QVERIFY(w.session().config().legs);
    QVERIFY(w.robot()->legs());
    QVERIFY(standUp->isEnabled());
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.robot()->sample().time > 0.5, 10000);
    // On both feet, the CoP inside the soles. (In the sanitizer tree, beside another test's
    // learning on the other core, the real-time start may rock it before it stands.)
    QTRY_VERIFY_WITH_TIMEOUT(w.robot()->sample().bearing == 3 && w.robot()->sample().margin_m > 0.0, 10000);
    QVERIFY(w.session().push(robian::Axis::kX, 60.0, 2.0));  // twice its threshold
    QTRY_VERIFY_WITH_TIMEOUT(w.robot()->sample().fallen, 10000);
    const QImage fallen = w.robot()->grab().toImage();
    standUp->click();
    QTRY_VERIFY_WITH_TIMEOUT(!w.robot()->sample().fallen, 5000);
    QVERIFY(w.robot()->grab().toImage() != fallen);
    w.pause();
    // Back to the trunk bolted down: no legs, nothing to stand up.
    w.plantChooser()->setCurrentIndex(3);
    QCOMPARE(w.applySetup(), QString());
    QVERIFY(!w.session().config().legs);
    QVERIFY(!w.robot()->legs());
    QVERIFY(!standUp->isEnabled());
    QVERIFY(!w.session().stand_up());
  }

  void theLinkIsAPlantChoiceWithItsStateInView() {
    robian::testing::BoardThread serving;
    const robian::BoardServer& board = serving.server;
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    w.plantChooser()->setCurrentIndex(1);
    w.boardAddress()->setText("127.0.0.1:1");  // nobody there
    QVERIFY(!w.applySetup().isEmpty());
    QVERIFY(dynamic_cast<robian::ClockedPlant*>(&w.session().plant()) != nullptr);  // unchanged: the torso
    w.boardAddress()->setText(QString::fromStdString(board.endpoint().to_string()));
    QCOMPARE(w.applySetup(), QString());
    QVERIFY(dynamic_cast<robian::LinkPlant*>(&w.session().plant()) != nullptr);
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.forceScope()->sampleCount(1) > 50, 10000);
    QTRY_VERIFY_WITH_TIMEOUT(w.statusText()->text().contains("link connected"), 5000);
    QVERIFY(std::abs(w.forceScope()->latest(1)) < 5.0);  // less the weight, from the board
    w.pause();
  }

  // An emulator that takes its client's pushes is pushed from the workbench as the simulation is:
  // the push buttons are enabled and a push moves the measured force; without the choice, not.
  void aBoardThatTakesPushesIsPushedFromTheWorkbench() {
    robian::BoardOptions o;
    o.client_pushes = true;
    robian::testing::BoardThread serving(o);
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    w.plantChooser()->setCurrentIndex(1);
    w.boardAddress()->setText(QString::fromStdString(serving.server.endpoint().to_string()));
    QCOMPARE(w.applySetup(), QString());  // unchecked: the board's pushes, none of ours
    QVERIFY(!w.session().takes_pushes());
    QVERIFY(!w.pushesBox()->isEnabled());
    QVERIFY(!w.session().push(robian::Axis::kX, 40.0, 3.0));
    // The board serves one client: Apply again at once, and the new session's connection waits
    // out the first's stop time (0.5 s) within its timeout, instead of failing as busy.
    w.boardPushes()->setChecked(true);
    QCOMPARE(w.applySetup(), QString());
    QVERIFY(w.session().takes_pushes());
    QVERIFY(w.pushesBox()->isEnabled());
    w.session().controller().set_learning(false);
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.forceScope()->sampleCount(0) > 50, 10000);
    QVERIFY(w.session().push(robian::Axis::kX, 40.0, 3.0));
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(w.forceScope()->latest(0)) > 20.0, 5000);  // the board's F_X
    QVERIFY(serving.server.counters().pushes_taken.load() > 0);
    w.pause();
  }

  // Run the experiment: robian run's, on a fresh torso and the steering schedule, beside the
  // references; the scopes follow it with a marker per stage, the result table shows none, the
  // learned controller and the references, and the report saves as report.json.
  void theExperimentRunsAsRobianRunAndShowsItsResult() {
    auto c = config();
    c.stand_s = 0.5;
    c.learn_s = 10.0;  // the paper's schedule pushes from 6 s on
    c.steer_s = 2.0;
    MainWindow w(c);
    w.setPromptOnClose(false);
    w.show();
    QCOMPARE(w.experiment()->table()->rowCount(), 0);
    QCOMPARE(w.runExperiment(), QString());
    QVERIFY(w.experiment()->running());
    w.start();  // refused while the experiment runs: one thing in the scopes at a time
    QVERIFY(!w.session().running());
    QVERIFY(!w.runExperiment().isEmpty());  // and a second experiment
    QTRY_VERIFY_WITH_TIMEOUT(!w.experiment()->running(), 60000);
    QVERIFY2(w.experiment()->hasReport(), qPrintable(w.experiment()->notes()->text()));
    const nlohmann::json& j = *w.experiment()->report();
    QCOMPARE(w.experiment()->table()->rowCount(), 4);  // none, learned, reflex, oracle: no yardsticks
    QCOMPARE(w.experiment()->table()->verticalHeaderItem(0)->text(), QString("none"));
    QCOMPARE(w.experiment()->table()->item(0, 0)->text(),
             QString::number(j["baseline"]["rms_force_N"]["x"].get<double>(), 'f', 3));
    QVERIFY(w.experiment()->table()->item(1, 3)->text().endsWith("%"));
    QVERIFY(w.forceScope()->sampleCount(0) > 1000);  // the stand, learning and steering: 1250 steps
    // A marker per stage: the stand's and the learning's (0.5 s apart) share one label.
    QCOMPARE(w.forceScope()->markerCount(), 2);
    QCOMPARE(w.forceScope()->markerLabel(0), QString("stand\nlearning"));
    QCOMPARE(w.forceScope()->markerLabel(1), QString("steering, frozen"));
    const QString path = settings_.path() + "/report.json";
    QCOMPARE(w.saveReportTo(path), QString());
    QFile saved(path);
    QVERIFY(saved.open(QIODevice::ReadOnly));
    QCOMPARE(nlohmann::json::parse(saved.readAll().toStdString()), j);
    QVERIFY(!w.saveReportTo("/nonexistent-dir/report.json").isEmpty());

    // Stop ends a run under way: no report, and the panel says why. (It ends once the references,
    // computed beside it, have finished: the reflex's design grows with the learning stage.)
    c.learn_s = 60.0;
    MainWindow again(c);
    again.setPromptOnClose(false);
    QCOMPARE(again.runExperiment(), QString());
    QTest::qWait(200);
    again.stop();
    QTRY_VERIFY_WITH_TIMEOUT(!again.experiment()->running(), 30000);
    QVERIFY(!again.experiment()->hasReport());
    QVERIFY(again.experiment()->notes()->text().contains("stopped"));
    QVERIFY(!again.saveReportTo(path).isEmpty());
  }

  // The status bar shows the step the learner takes once eta has decayed (learning.eta_decay_s),
  // beside eta as set.
  void theEtaShownSaysWhatItHasDecayedTo() {
    auto c = config();
    c.controller.learner.eta_decay_updates = 2.0;
    MainWindow w(c);
    w.setPromptOnClose(false);
    w.show();
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.session().controller().counters().applied.load() > 3, 10000);
    QTRY_VERIFY_WITH_TIMEOUT(w.statusText()->text().contains("decayed to"), 5000);
    w.pause();
  }

  void theExperimentGoesThroughItsStages() {
    auto c = config();
    c.stand_s = 0.3;
    c.learn_s = 2.0;  // seen by polling the window, which a loaded machine may leave unpainted a while
    MainWindow w(c);
    w.setPromptOnClose(false);
    w.show();
    w.runLiveStages();
    QCOMPARE(w.stage(), robian::Stage::kStand);
    QVERIFY(!w.session().controller().learning());
    QTRY_COMPARE_WITH_TIMEOUT(w.stage(), robian::Stage::kLearn, 10000);
    QVERIFY(w.session().controller().learning());
    QTRY_COMPARE_WITH_TIMEOUT(w.stage(), robian::Stage::kSteer, 10000);
    QVERIFY(!w.session().controller().learning());
    QVERIFY(w.session().controller().counters().applied.load() > 0);
    // The stage changes show on the plots: the window follows the engine within a display tick.
    QTRY_VERIFY_WITH_TIMEOUT(w.forceScope()->markerCount() >= 2, 2000);
    w.pause();
  }
};

QTEST_MAIN(WorkbenchTest)
#include "workbench_test.moc"
