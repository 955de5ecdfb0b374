// The workbench driven as a user would, with QTest (under Xvfb in ctest): start and stop,
// parameters reaching the engine, plots receiving data, a push showing on the force plot,
// network files through the same code the dialogs use, and bad input.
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
#include "engine/runtime/trace.h"
#include "plant/link/board_server.h"
#include "plant/link/link_plant.h"
#include "tests/plant/link/board_thread.h"
#include "widgets/learning_curve.h"
#include "widgets/network_view.h"
#include "widgets/robot_view.h"
#include "widgets/scope.h"
#include "widgets/timing_lanes.h"

using robian::MainWindow;

class WorkbenchTest : public QObject {
  Q_OBJECT

  robian::ExperimentConfig config() {
    auto c = robian::load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
    c.torso.sensor.force_noise_N = 0.0;
    return c;
  }
  // Lets the engine run and the display timer drain, for about `ms` of wall time.
  static void runFor(int ms) { QTest::qWait(ms); }

  // The window's settings (recent networks) go here, never into the user's own.
  QTemporaryDir settings_;

 private slots:
  void initTestCase() {
    QVERIFY(settings_.isValid());
    QSettings::setPath(QSettings::NativeFormat, QSettings::UserScope, settings_.path());
  }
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

  void networksSaveAndLoadThroughTheDialogsCode() {
    QTemporaryDir dir;
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.session().controller().counters().applied.load() > 3, 10000);
    w.pause();
    QVERIFY(w.hasUnsavedNetwork());
    const QString path = dir.filePath("net.json");
    QCOMPARE(w.saveNetworkTo(path), QString());
    QVERIFY(!w.hasUnsavedNetwork());
    // Remembered among the recent networks, in the tests' private settings.
    QVERIFY(QFile::exists(settings_.filePath("ROBIAN/Workbench.conf")));
    QCOMPARE(QSettings("ROBIAN", "Workbench").value("recentNetworks").toStringList().value(0), path);
    const robian::NetworkDocument saved = robian::load_network(path.toStdString());
    QVERIFY(saved.parameters == w.session().controller().parameters());
    // Its provenance: the tool, the time, the experiment inline and its seed.
    QVERIFY(QString::fromStdString(saved.metadata.at("created_by"))
                .startsWith("\"robian-workbench 0.1.0 (commit "));
    QVERIFY(saved.metadata.count("created_at"));
    QCOMPARE(nlohmann::json::parse(saved.metadata.at("experiment")), w.model().config().document);
    QCOMPARE(saved.metadata.at("seed"), std::to_string(w.model().config().seed));

    // Load it into a fresh window and steer with it frozen.
    MainWindow other(config());
    other.setPromptOnClose(false);
    QCOMPARE(other.loadNetworkFrom(path), QString());
    other.session().controller().set_learning(false);
    other.start();
    QTRY_VERIFY_WITH_TIMEOUT(other.session().controller().parameters() == saved.parameters, 10000);
    other.pause();
  }

  void aBadNetworkFileShowsTheErrorAndChangesNothing() {
    QTemporaryDir dir;
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.session().controller().counters().applied.load() > 2, 10000);
    const auto propagations = w.session().controller().counters().propagations.load();
    const QString bad = dir.filePath("bad.json");
    {
      QFile f(bad);
      QVERIFY(f.open(QIODevice::WriteOnly));
      f.write("{\"format\": \"robian-ctrnn\", \"version\": 1, \"dt\": 0.01");
    }
    const QString error = w.loadNetworkFrom(bad);
    QVERIFY2(error.contains("bad.json"), qPrintable(error));
    QVERIFY(w.session().running());  // the experiment goes on
    QTRY_VERIFY_WITH_TIMEOUT(w.session().controller().counters().propagations.load() > propagations + 5,
                             5000);
    // A network of another shape is refused too.
    robian::NetworkDocument other;
    other.spec = robian::NetworkSpec{robian::Topology{6, 8, 3}, robian::Activation::kTanh, 0.01};
    other.parameters = robian::initial_parameters(other.spec, robian::InitRanges{}, 1);
    robian::save_network(dir.filePath("other.json").toStdString(), other);
    QVERIFY(w.loadNetworkFrom(dir.filePath("other.json")).contains("6-8-3"));
    QVERIFY(!w.loadNetworkFrom(dir.filePath("missing.json")).isEmpty());
    w.pause();
  }

  void recordsTheTraceColumnsAndExportsThePlots() {
    QTemporaryDir dir;
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    QCOMPARE(w.startRecording(dir.filePath("rec.csv")), QString());
    QVERIFY(w.recording());
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.forceScope()->sampleCount(0) > 30, 10000);
    w.pause();
    w.drainTelemetry();
    w.stopRecording();
    QFile f(dir.filePath("rec.csv"));
    QVERIFY(f.open(QIODevice::ReadOnly));
    const QList<QByteArray> lines = f.readAll().split('\n');
    // The columns of robian run's trace.csv.
    QCOMPARE(lines.front(),
             QByteArray("time,stage,fx,fy,fz,mx,my,mz,out_x,out_y,out_z,target_x,target_y,target_z,"
                        "pos_x,pos_y,pos_z,ext_x,ext_y,ext_z,cost,version,in_x,in_y,in_z,err_x,err_y,err_z"));
    QVERIFY(lines.size() > 30);
    QCOMPARE(lines[1].split(',').size(), lines[0].split(',').size());
    QVERIFY(w.startRecording(dir.filePath("no/such/dir/rec.csv")).contains("rec.csv"));
    QVERIFY(!w.recording());
    // A recording the disk refuses (/dev/full: "No space left on device") stops at its first
    // refused row, and the status bar says why.
    QCOMPARE(w.startRecording("/dev/full"), QString());
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(!w.recording(), 10000);
    w.pause();
    QVERIFY2(w.statusBar()->currentMessage().contains("/dev/full: the trace could not be written completely "
                                                      "(No space left on device)"),
             qPrintable(w.statusBar()->currentMessage()));
    QVERIFY(w.forceScope()->visibleRangeCsv().startsWith("time,F_X,F_Y,F_Z\n"));
  }

  // File > Export plot: every plot as PNG, SVG and PDF at the size asked, a scope's shown range as
  // CSV; a bad suffix, size, plot or file named, and nothing left behind.
  void everyPlotExportsAtTheChosenSize() {
    QTemporaryDir dir;
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.resize(1400, 900);
    w.show();
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.forceScope()->sampleCount(0) > 100, 10000);
    w.pause();
    QCOMPARE(w.plotNames().size(), 17);  // the learning tab's eight too
    for (const QString& name : w.plotNames()) {
      const QString base = dir.filePath(QString(name).replace(' ', '_'));
      QCOMPARE(w.exportPlotTo(name, base + ".png", QSize(800, 500)), QString());
      QCOMPARE(QImage(base + ".png").size(), QSize(800, 500));
      QCOMPARE(w.exportPlotTo(name, base + ".svg", QSize(640, 400)), QString());
      QFile svg(base + ".svg");
      QVERIFY(svg.open(QIODevice::ReadOnly));
      const QByteArray text = svg.readAll();
      QVERIFY2(text.contains("<svg") && text.contains("viewBox=\"0 0 640 400\""), qPrintable(name));
      QCOMPARE(w.exportPlotTo(name, base + ".pdf", QSize(960, 480)), QString());
      QFile pdf(base + ".pdf");
      QVERIFY(pdf.open(QIODevice::ReadOnly));
      QVERIFY(pdf.read(5) == "%PDF-");
      QVERIFY2(pdf.size() > 1000, qPrintable(name));
    }
    // The force plot's PNG is not blank: its curves are drawn.
    const QImage forces(dir.filePath("forces.png"));
    QSet<QRgb> colours;
    for (int y = 0; y < forces.height(); y += 4)
      for (int x = 0; x < forces.width(); x += 4) colours.insert(forces.pixel(x, y));
    QVERIFY(colours.size() > 10);
    // An earlier file is replaced whole by a new export, and kept by a refused one.
    QCOMPARE(w.exportPlotTo("forces", dir.filePath("forces.png"), QSize(300, 200)), QString());
    QCOMPARE(QImage(dir.filePath("forces.png")).size(), QSize(300, 200));
    QVERIFY(!w.exportPlotTo("forces", dir.filePath("forces.png"), QSize(30, 200)).isEmpty());
    QCOMPARE(QImage(dir.filePath("forces.png")).size(), QSize(300, 200));
    // The shown range of a scope as CSV.
    QCOMPARE(w.exportPlotTo("cost", dir.filePath("cost.csv"), QSize(800, 500)), QString());
    QFile csv(dir.filePath("cost.csv"));
    QVERIFY(csv.open(QIODevice::ReadOnly));
    QVERIFY(csv.readLine().startsWith("time,"));
    QVERIFY(csv.readAll().count('\n') > 50);
    // Refusals.
    QVERIFY(w.exportPlotTo("network", dir.filePath("n.csv"), QSize(800, 500)).contains("only the scopes"));
    QVERIFY(w.exportPlotTo("forces", dir.filePath("f.gif"), QSize(800, 500)).contains(".png, .jpg"));
    QVERIFY(w.exportPlotTo("forces", dir.filePath("f.png"), QSize(10, 500)).contains("[64, 10000]"));
    QVERIFY(w.exportPlotTo("forces", dir.filePath("f.png"), QSize(800, 20000)).contains("[64, 10000]"));
    QVERIFY(w.exportPlotTo("nothing", dir.filePath("f.png"), QSize(800, 500)).contains("no such plot"));
    QVERIFY(w.exportPlotTo("forces", "/nonexistent-dir/f.png", QSize(800, 500))
                .contains("/nonexistent-dir/f.png"));
    QVERIFY(w.exportPlotTo("forces", "/nonexistent-dir/f.pdf", QSize(800, 500)).contains("cannot write"));
    QVERIFY(w.exportPlotTo("forces", "/nonexistent-dir/f.svg", QSize(800, 500)).contains("cannot write"));
    QVERIFY(!QFile::exists(dir.filePath("f.png")) && !QFile::exists(dir.filePath("f.png.partial")));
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

  void theSetupAppliesAsAWholeOrNotAtAll() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.setup().hidden->setValue(8);
    w.setup().propagation->setValue(5);
    w.setup().errorMode->setCurrentText("sensitivity");
    QCOMPARE(w.applySetup(), QString());
    QCOMPARE(w.session().controller().config().spec.topology.hidden, 8);
    QCOMPARE(w.session().controller().config().spec.dt, 0.005);
    QCOMPARE(w.session().controller().config().error_mode, robian::ErrorMode::kSensitivity);
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.forceScope()->sampleCount(0) > 20, 10000);
    w.pause();
    // A bad combination: initial T must exceed dt (5 ms); nothing changes.
    w.setup().hidden->setValue(3);
    w.setup().tauMax->setValue(0.004);
    const QString error = w.applySetup();
    QVERIFY2(!error.isEmpty(), "expected an error");
    QCOMPARE(w.session().controller().config().spec.topology.hidden, 8);
    w.setup().weightMin->setValue(3.0);
    w.setup().weightMax->setValue(-3.0);
    w.setup().tauMax->setValue(1.0);
    QVERIFY(!w.applySetup().isEmpty());
    QCOMPARE(w.session().controller().config().spec.topology.hidden, 8);
  }

  // The panel's fields are the experiment file's keys: a refusal names the key, Save as writes
  // the fields as shown (checked first), and Open runs the file, the panel showing it.
  void experimentFilesOpenAndSaveThroughTheirFields() {
    QTemporaryDir dir;
    MainWindow w(config());
    w.setPromptOnClose(false);
    QVERIFY(w.windowTitle().endsWith("paper.json"));
    const robian::ExperimentConfig before = w.model().config();
    w.setup().hidden->setValue(7);
    w.setup().learnS->setValue(3.0);
    w.setup().guardWindow->setValue(0.5);
    w.etaBox()->setValue(0.002);
    const QString path = dir.filePath("mine.json");
    QCOMPARE(w.saveExperimentTo(path), QString());
    QCOMPARE(w.model().config().document, before.document);  // saved, not applied
    const robian::ExperimentConfig saved =
        robian::load_experiment(path.toStdString());  // robian run's reader
    QCOMPARE(saved.controller.spec.topology.hidden, 7);
    QCOMPARE(saved.learn_s, 3.0);
    QCOMPARE(saved.controller.guard_window_s, 0.5);
    QCOMPARE(saved.controller.learner.eta, 0.002);
    QCOMPARE(saved.steer_s, before.steer_s);
    QCOMPARE(saved.seed, before.seed);
    // Only the fields touched were written: the rest is the file's own.
    nlohmann::json expected = before.document;
    expected["network"]["topology"] = {6, 7, 3};
    expected["stages"]["learn_s"] = 3.0;
    expected["learning"]["guard"]["window_s"] = 0.5;
    expected["learning"]["eta"] = 0.002;
    QCOMPARE(saved.document, expected);

    // Refused, naming the key; nothing written, nothing applied.
    w.setup().maxWindow->setValue(5);  // below W_T = 10
    QVERIFY(w.saveExperimentTo(dir.filePath("bad.json")).contains("learning.window"));
    QVERIFY(!QFile::exists(dir.filePath("bad.json")));
    QVERIFY(w.applySetup().contains("larger than the history"));
    QCOMPARE(w.session().controller().config().max_window, before.controller.max_window);
    w.setup().maxWindow->setValue(100);
    w.setup().guardWindow->setValue(0.005);  // shorter than P (10 ms)
    QVERIFY(w.applySetup().contains("learning.guard.window_s"));
    w.setup().guardWindow->setValue(0.5);
    QVERIFY(w.saveExperimentTo("/nonexistent-dir/e.json").contains("/nonexistent-dir/e.json"));

    // Open: a new session on the file, the panel and the title showing it.
    QCOMPARE(w.openExperimentFrom(path), QString());
    QCOMPARE(w.session().controller().config().spec.topology.hidden, 7);
    QCOMPARE(w.setup().hidden->value(), 7);
    QCOMPARE(w.setup().learnS->value(), 3.0);
    QCOMPARE(w.setup().guardWindow->value(), 0.5);
    QCOMPARE(w.etaBox()->value(), 0.002);
    QVERIFY(w.windowTitle().endsWith("mine.json"));
    // A bad file: its error, and the session as it was.
    QFile broken(dir.filePath("broken.json"));
    QVERIFY(broken.open(QIODevice::WriteOnly));
    broken.write("{\"format\": \"robian-experiment\", \"version\": 1, \"seed\": 1, \"stagse\": {}}");
    broken.close();
    const QString error = w.openExperimentFrom(dir.filePath("broken.json"));
    QVERIFY2(error.contains("broken.json"), qPrintable(error));
    QCOMPARE(w.session().controller().config().spec.topology.hidden, 7);
    QVERIFY(w.windowTitle().endsWith("mine.json"));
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

  void aRunIsReviewedInTheScopesWithItsReport() {
    QTemporaryDir dir;
    auto c = config();
    c.stand_s = 0.5;
    c.learn_s = 15.0;
    c.steer_s = 2.0;
    QDir().mkpath(dir.filePath("run"));
    robian::ExperimentOptions options;
    options.trace_csv = dir.filePath("run/trace.csv").toStdString();
    const robian::ExperimentReport report = robian::run_experiment(c, options);
    {
      QFile f(dir.filePath("run/report.json"));
      QVERIFY(f.open(QIODevice::WriteOnly));
      f.write(QByteArray::fromStdString(report.to_json().dump(2)));
    }
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    QCOMPARE(w.openRunFrom(dir.filePath("run")), QString());
    const int rows = 1750;  // 0.5 + 15 + 2 s at 10 ms
    QCOMPARE(w.forceScope()->sampleCount(0), rows);
    QCOMPARE(w.forceScope()->markerCount(), 2);  // stand and learning share a label; steering
    QCOMPARE(w.experiment()->table()->rowCount(), 4);
    QCOMPARE(w.experiment()->table()->item(0, 0)->text(), QString::number(report.none.rms[0], 'f', 3));
    QCOMPARE(w.learningCurve()->windowEnds().size(), std::size_t{1});  // one whole 10 s window of learning
    // The slider moves the scopes' window over the run: its end first, then its start.
    QSlider* slider = w.scopes()->reviewSlider();
    QCOMPARE(w.forceScope()->axisInterval(QwtAxis::XBottom).maxValue(), 17.49);
    QCOMPARE(w.robot()->sample().time, 17.49);  // the robot at the window's end
    slider->setValue(0);
    QCOMPARE(w.forceScope()->axisInterval(QwtAxis::XBottom).minValue(), 0.0);
    QVERIFY(std::abs(w.robot()->sample().time - 10.0) < 0.011);
    slider->setValue(500);
    QVERIFY(std::abs(w.forceScope()->axisInterval(QwtAxis::XBottom).maxValue() - (10.0 + 7.49 / 2)) < 0.01);
    // The live session does not draw over it, until Start.
    w.session().start();
    runFor(300);
    w.session().pause();
    runFor(50);
    QCOMPARE(w.forceScope()->sampleCount(0), rows);
    w.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.forceScope()->sampleCount(0) > 0 && w.forceScope()->sampleCount(0) < rows,
                             5000);
    QVERIFY(!w.scopes()->reviewing());
    w.pause();

    // A run longer than the scopes' ring is held whole; an interrupted run's partial trace opens.
    QDir().mkpath(dir.filePath("long"));
    {
      robian::TraceWriter trace(dir.filePath("long/trace.csv.partial").toStdString());
      for (int i = 0; i < 20000; ++i) {
        robian::StepSample step;
        step.time = 0.01 * i;
        trace.write(step, 0.0, i < 450 ? 0 : 1);
      }
      trace.finish();
      QFile f(dir.filePath("long/trace.csv.partial"));
      QVERIFY(f.open(QIODevice::Append));
      f.write("# interrupted: the run was stopped by a signal before it finished\n");
    }
    QCOMPARE(w.openRunFrom(dir.filePath("long")), QString());
    QCOMPARE(w.forceScope()->sampleCount(0), 20000);

    // Refusals: each names what is wrong; the review shown stays.
    QVERIFY(w.openRunFrom(dir.filePath("nothing-here")).contains("not a run's directory"));
    QDir().mkpath(dir.filePath("empty"));
    QVERIFY(w.openRunFrom(dir.filePath("empty")).contains("neither report.json nor trace.csv"));
    QDir().mkpath(dir.filePath("bad"));
    {
      QFile f(dir.filePath("bad/trace.csv"));
      QVERIFY(f.open(QIODevice::WriteOnly));
      f.write(QByteArray(robian::TraceWriter::kHeader) + "\n0.01,0,1,2,x\n");
    }
    QVERIFY(w.openRunFrom(dir.filePath("bad")).contains("trace.csv: line 2: 5 columns, expected 28"));
    {
      QFile f(dir.filePath("bad/trace.csv"));
      QVERIFY(f.open(QIODevice::WriteOnly));
      f.write(QByteArray(robian::TraceWriter::kHeader) + "\n");
      QFile r(dir.filePath("bad/report.json"));
      QVERIFY(r.open(QIODevice::WriteOnly));
      r.write("{\"format\": \"robian-ctrnn\"}");
    }
    QVERIFY(w.openRunFrom(dir.filePath("bad")).contains("not a report"));
    {
      QFile r(dir.filePath("bad/report.json"));
      QVERIFY(r.open(QIODevice::WriteOnly));
      r.write("{\"format\": \"robian-report\", \"baseline\": {}}");  // damaged: no settings
    }
    QVERIFY(w.openRunFrom(dir.filePath("bad")).contains("report.json: not a report this build reads"));
    QCOMPARE(w.forceScope()->sampleCount(0), 20000);
    QCOMPARE(w.experiment()->table()->rowCount(), 4);  // the first run's, still
  }

  // A field that does not apply to the chosen mode, rule or input is greyed.
  void fieldsThatDoNotApplyAreGreyed() {
    MainWindow w(robian::load_experiment(ROBIAN_RESOURCES "/experiments/improved.json"));
    w.setPromptOnClose(false);
    auto& e = w.setup();
    QCOMPARE(e.errorMode->currentText(), QString("closed_loop"));
    QVERIFY(e.replay->isEnabled() && e.replay->isChecked());
    QVERIFY(e.positionCost->isEnabled());
    e.forceInput->setCurrentText("measured");
    QVERIFY(!e.replay->isEnabled());  // replay needs the push estimate
    QVERIFY(e.identifyDelay->isEnabled());
    e.errorMode->setCurrentText("paper");
    QVERIFY(!e.positionCost->isEnabled());
    QVERIFY(!e.identifyDelay->isEnabled());  // no loop model in the paper's mode with measured forces
    e.initRule->setCurrentText("scaled");
    QVERIFY(e.initGain->isEnabled());
    QVERIFY(!e.weightMin->isEnabled());
    e.initRule->setCurrentText("table3");
    QVERIFY(!e.initGain->isEnabled());
    e.stepRule->setCurrentText("gradient");
    QVERIFY(!e.beta1->isEnabled());
    e.stepRule->setCurrentText("normalized");
    QVERIFY(e.beta1->isEnabled() && e.beta2->isEnabled());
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
    QVERIFY(std::abs(w.forceScope()->latest(1)) < 5.0);  // F_Y less the weight, from the board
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

  // A screenshot turns the scopes' cursor read-outs off (--screenshot): with the pointer over a
  // plot the read-out box is drawn, and without it the picture has none.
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

  // An Apply refused for a bad value shows why where it can be seen: the panel scrolls to the
  // message (below the fold at the default size), and the status bar says it too.
  void aRefusedApplyShowsItsMessageInView() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    w.resize(1200, 640);  // a laptop's window: the setup's message well below the fold
    QTest::qWait(50);
    w.plantChooser()->setCurrentIndex(1);
    w.boardAddress()->setText("nonsense");
    QLabel* hidden = w.setup().message;
    QVERIFY(hidden->visibleRegion().isEmpty());  // (out of view before Apply)
    QPushButton* apply = nullptr;
    for (QPushButton* b : w.findChildren<QPushButton*>())
      if (b->text().startsWith("Apply")) apply = b;
    QVERIFY(apply);
    QLabel* message = w.setup().message;
    QTest::mouseClick(apply, Qt::LeftButton);
    QTRY_VERIFY(!message->text().isEmpty());
    QTRY_VERIFY_WITH_TIMEOUT(message->visibleRegion().boundingRect().size() == message->size(),
                             2000);  // whole
    QVERIFY(w.statusBar()->currentMessage().contains("Apply refused"));
  }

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

  void theSetupPanelSelectsTheClosedLoopModeAndTheGenericStart() {
    MainWindow w(config());
    w.setPromptOnClose(false);
    auto& s = w.setup();
    s.errorMode->setCurrentText("closed_loop");
    s.initRule->setCurrentText("scaled");
    s.initGain->setValue(0.5);
    s.tauMin->setValue(0.05);
    s.forceInput->setCurrentText("push_estimate");
    QCOMPARE(w.applySetup(), QString());
    const auto& k = w.session().controller().config();
    QCOMPARE(k.error_mode, robian::ErrorMode::kClosedLoop);
    QCOMPARE(k.force_input, robian::ForceInput::kPushEstimate);
    // The scaled rule's weights: within +-gain / sqrt(n), n the 14 neurons.
    const auto p = w.session().controller().parameters();
    QVERIFY(p.weights().cwiseAbs().maxCoeff() <= 0.5 / std::sqrt(14.0));
    QVERIFY(p.tau().tail(8).minCoeff() >= 0.05);
    // A minimum above the maximum is refused, nothing changed.
    s.tauMin->setValue(5.0);
    s.tauMax->setValue(1.0);
    QVERIFY(!w.applySetup().isEmpty());
    QCOMPARE(w.session().controller().config().force_input, robian::ForceInput::kPushEstimate);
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

QTEST_MAIN(WorkbenchTest)
#include "workbench_test.moc"
