// The workbench's files and setup, driven as a user would with QTest (under Xvfb in ctest):
// networks saved and loaded through the dialogs' code, a bad network refused, recordings with the
// trace's columns, every plot exported at the size asked, the setup applied whole or not at all,
// experiment files opened and saved through their fields, a run reviewed, fields greyed where they
// do not apply, a refused Apply's message in view.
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

class WorkbenchFilesTest : public QObject {
  Q_OBJECT

  static robian::ExperimentConfig config() { return robian::testing::workbench_config(); }
  static void runFor(int ms) { robian::testing::run_for(ms); }
  QTemporaryDir settings_;  // the window's settings (recent networks) go here, never into the user's own

 private slots:
  void initTestCase() { QVERIFY(robian::testing::use_settings_in(settings_)); }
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
                        "pos_x,pos_y,pos_z,ext_x,ext_y,ext_z,cost,version,in_x,in_y,in_z,err_x,err_y,err_z,"
                        "bearing,fallen,cop_x,cop_z,margin"));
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
    QVERIFY(w.openRunFrom(dir.filePath("bad")).contains("trace.csv: line 2: 5 columns, expected 33"));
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
};

QTEST_MAIN(WorkbenchFilesTest)
#include "workbench_files_test.moc"
