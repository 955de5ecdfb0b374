// robian-workbench: the supervision GUI. With no arguments it opens on the ODE torso with the
// paper's settings, ready to Start.
//
//   robian-workbench [--config EXPERIMENT.json] [--seed N] [--open-run DIR [--overlay TRACE]...]
//                    [--board ADDRESS:PORT [--key
//   FILE]
//   [--board-pushes]]
//                    [--start | --experiment] [--references]
//                    [--screenshot FILE --after S] [--lockstep | --realtime] [--experiment-report OUT.json]
//
// --start begins the experiment's stages on the live torso at once (demonstrations, checks),
// --experiment robian run's experiment;
// --screenshot saves a PNG of the window after S seconds and quits (the README's screenshot is made
// this way, on Xvfb); --experiment-report runs robian run's experiment in the window, writes its
// report.json and quits, 0 when written, 1 otherwise (scripts: the same figures as robian run).
#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QCommandLineParser>
#include <QFileInfo>
#include <QLineEdit>
#include <QMessageBox>
#include <QPixmap>
#include <QTimer>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "app/support/install_paths.h"
#include "app/workbench/experiment_panel.h"
#include "app/workbench/main_window.h"
#include "app/workbench/references_panel.h"
#include "widgets/scope.h"

namespace {

// Whether Qt will find a display: a platform named, or an X or Wayland display to connect to.
// Without one QApplication aborts (SIGABRT), so the workbench says so first.
bool has_display() {
  for (const char* name : {"QT_QPA_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY"})
    if (const char* v = std::getenv(name); v != nullptr && *v != '\0') return true;
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  // The command line is read before the application exists: --help, --version and every usage
  // problem or bad value must answer without a display (a terminal over ssh, a script).
  QCoreApplication::setApplicationName("robian-workbench");
  QCoreApplication::setApplicationVersion(QString::fromStdString(
      std::string(robian::app::version()) + " (commit " + std::string(robian::app::commit()) + ")"));
  QStringList arguments;
  for (int i = 0; i < argc; ++i) arguments << QString::fromLocal8Bit(argv[i]);
  QCommandLineParser parser;
  parser.setApplicationDescription("ROBIAN Workbench: on-line learning of robot balance");
  const QCommandLineOption help = parser.addHelpOption();
  const QCommandLineOption version = parser.addVersionOption();
  QCommandLineOption config({"c", "config"},
                            "experiment file (default: experiments/improved.json of the resources, learning "
                            "with replay; experiments/paper.json has the paper's settings)",
                            "file");
  QCommandLineOption start("start", "start the experiment at once");
  QCommandLineOption screenshot("screenshot", "save a PNG of the window and quit", "file");
  QCommandLineOption after("after", "seconds before --screenshot", "seconds", "5");
  QCommandLineOption pushAt("push-at", "with --screenshot: a +X push of 15 N this many seconds in",
                            "seconds");
  QCommandLineOption tab("tab",
                         "show this tab (0 oscilloscopes, 1 moments, 2 task timing, 3 network, 4 learning "
                         "curve, 5 experiment, 6 robot, 7 learning)",
                         "index", "0");
  QCommandLineOption references("references", "compute the references (none, reflex, oracle) at once");
  QCommandLineOption seed("seed", "seed of the network, the push schedules and the sensor noise (the file's)",
                          "N");
  QCommandLineOption lockstep("lockstep", "run the experiment in lockstep (the default)");
  QCommandLineOption realtime("realtime", "run the experiment in real time");
  QCommandLineOption board("board",
                           "the plant: the board at ADDRESS:PORT over the link (robian-board, a robot's)",
                           "address:port");
  QCommandLineOption key("key", "with --board: the pre-shared key file", "file");
  QCommandLineOption boardPushes("board-pushes",
                                 "with --board: push it on the experiment's schedule (robian-board "
                                 "--client-pushes)");
  QCommandLineOption runIt("experiment",
                           "run robian run's experiment at once (its result in the Experiment tab)");
  QCommandLineOption report("experiment-report",
                            "run robian run's experiment in the window, write its report here and quit",
                            "file");
  QCommandLineOption overlay("overlay",
                             "overlay a trace over the scopes as dashed curves (File > Overlay a trace): "
                             "another run's trace.csv or directory, a reference's trace; repeatable",
                             "trace");
  QCommandLineOption openRun(
      "open-run", "review a run: its trace in the scopes, its report (File > Open run)", "directory");
  parser.addOptions({config, seed, board, key, boardPushes, start, runIt, screenshot, after, pushAt, tab,
                     references, lockstep, realtime, report, openRun, overlay});
  // The exit statuses of docs/cli.md, as the other tools give them: 2 for a usage problem (an
  // unknown option, a missing value, options that go together), before anything else; 1 for a
  // bad value or file.
  if (!parser.parse(arguments)) {
    std::fprintf(stderr, "robian-workbench: %s\n", qPrintable(parser.errorText()));
    return 2;
  }
  if (parser.isSet(help) || parser.isSet("help-all")) {
    // (Without an application, Qt's help names the program "<executable_name>".)
    std::fputs(qPrintable(parser.helpText().replace("<executable_name>", "robian-workbench")), stdout);
    return 0;
  }
  if (parser.isSet(version)) {
    std::printf("robian-workbench %s\n", qPrintable(QCoreApplication::applicationVersion()));
    return 0;
  }
  if (parser.isSet(lockstep) && parser.isSet(realtime)) {
    std::fprintf(stderr, "robian-workbench: --lockstep and --realtime exclude each other\n");
    return 2;
  }
  if (parser.isSet(report) && (parser.isSet(screenshot) || parser.isSet(start))) {
    std::fprintf(stderr, "robian-workbench: --experiment-report goes without --screenshot and --start\n");
    return 2;
  }
  for (const QCommandLineOption* needs_board : {&key, &boardPushes})
    if (parser.isSet(*needs_board) && !parser.isSet(board)) {
      std::fprintf(stderr, "robian-workbench: --%s goes with --board\n",
                   qPrintable(needs_board->names().front()));
      return 2;
    }
  if (parser.isSet(board) && parser.isSet(lockstep)) {
    std::fprintf(stderr, "robian-workbench: --board runs in real time only: not with --lockstep\n");
    return 2;
  }
  if (parser.isSet(runIt) && parser.isSet(start)) {
    std::fprintf(stderr, "robian-workbench: --experiment and --start exclude each other\n");
    return 2;
  }
  for (const QCommandLineOption* needs_screenshot : {&after, &pushAt})
    if (parser.isSet(*needs_screenshot) && !parser.isSet(screenshot)) {
      std::fprintf(stderr, "robian-workbench: --%s goes with --screenshot\n",
                   qPrintable(needs_screenshot->names().front()));
      return 2;
    }

  auto seconds_of = [&](const QCommandLineOption& option, double& out) {
    bool ok = false;
    out = parser.value(option).toDouble(&ok);
    if (ok && std::isfinite(out) && out >= 0 && out <= 86400) return true;
    std::fprintf(stderr, "robian-workbench: --%s %s: expected seconds in [0, 86400]\n",
                 qPrintable(option.names().front()), qPrintable(parser.value(option)));
    return false;
  };
  double seconds = 0.0, push_at = 0.0;
  if (!seconds_of(after, seconds)) return 1;
  if (parser.isSet(pushAt) && !seconds_of(pushAt, push_at)) return 1;
  bool tab_ok = false;
  const int tab_index = parser.value(tab).toInt(&tab_ok);
  if (!tab_ok || tab_index < 0 || tab_index > 7) {
    std::fprintf(stderr, "robian-workbench: --tab %s: expected 0 to 7\n", qPrintable(parser.value(tab)));
    return 1;
  }
  robian::ExperimentConfig experiment;
  try {
    const std::string file = parser.isSet(config)
                                 ? parser.value(config).toStdString()
                                 : robian::app::resource("experiments/improved.json").string();
    experiment = robian::load_experiment(file);
    if (parser.isSet(seed)) {  // as robian run --seed: the network's, the pushes' and the noise's
      bool ok = false;
      const qulonglong n = parser.value(seed).toULongLong(&ok);
      if (!ok)
        throw std::invalid_argument("--seed " + parser.value(seed).toStdString() +
                                    ": expected a whole number >= 0");
      try {
        experiment = robian::with_settings(experiment, {{"seed", n}});
      } catch (const std::exception& e) {
        throw std::invalid_argument("--seed " + parser.value(seed).toStdString() + ": " + e.what());
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "robian-workbench: %s\n", e.what());
    return 1;
  }
  if (!has_display()) {
    std::fprintf(stderr,
                 "robian-workbench: no display: neither DISPLAY nor WAYLAND_DISPLAY nor QT_QPA_PLATFORM is "
                 "set (run it on a desktop, under xvfb-run, or with QT_QPA_PLATFORM=offscreen)\n");
    return 1;
  }
  QApplication app(argc, argv);
  QGuiApplication::setDesktopFileName("robian-workbench");
  robian::MainWindow window(experiment);
  window.show();
  window.showTab(tab_index);
  window.schedulerChooser()->setCurrentIndex(parser.isSet(realtime) || parser.isSet(board) ? 1 : 0);
  if (parser.isSet(board)) {  // the plant chooser's board, connected as Apply connects it
    window.plantChooser()->setCurrentIndex(1);
    window.boardAddress()->setText(parser.value(board));
    window.keyFile()->setText(parser.value(key));
    window.boardPushes()->setChecked(parser.isSet(boardPushes));
    if (const QString error = window.applySetup(); !error.isEmpty()) {
      std::fprintf(stderr, "robian-workbench: --board %s: %s\n", qPrintable(parser.value(board)),
                   qPrintable(error));
      return 1;
    }
  }
  if (parser.isSet(openRun)) {
    if (const QString error = window.openRunFrom(parser.value(openRun)); !error.isEmpty()) {
      std::fprintf(stderr, "robian-workbench: --open-run: %s\n", qPrintable(error));
      return 1;
    }
    window.showTab(tab_index);
  }
  for (const QString& path : parser.values(overlay))
    if (const QString error = window.overlayFrom(path); !error.isEmpty()) {
      std::fprintf(stderr, "robian-workbench: --overlay %s: %s\n", qPrintable(path), qPrintable(error));
      return 1;
    }
  if (parser.isSet(start)) window.runLiveStages();
  if (parser.isSet(references)) window.references()->compute();
  int status = 0;
  bool screenshot_taken = false;
  if (parser.isSet(screenshot)) {
    window.setPromptOnClose(false);
    if (parser.isSet(pushAt))
      QTimer::singleShot(static_cast<int>(1000 * push_at), &window, [&] { window.push(0, +1); });
    // The scopes' cursor read-outs off first: they follow the pointer (on Xvfb it rests at the
    // screen's centre), which is no part of the picture.
    auto readouts_off = [&] {
      for (robian::Scope* scope : window.findChildren<robian::Scope*>()) scope->setReadout(false);
    };
    // (Both go to timers that fire after this block: what they hold of it is copied.)
    auto grab = [&, readouts_off] {
      if (screenshot_taken) return;  // (the timer's or the experiment's end, whichever comes first)
      screenshot_taken = true;
      readouts_off();
      const QString path = parser.value(screenshot);
      if (!window.grab().save(path)) {
        std::fprintf(stderr, "robian-workbench: cannot write %s\n", qPrintable(path));
        status = 1;
      }
      window.close();
    };
    QTimer::singleShot(std::max(0, static_cast<int>(1000 * seconds) - 150), &window, readouts_off);
    QTimer::singleShot(static_cast<int>(1000 * seconds), &window, grab);
    // With --experiment, at its end if that comes first (its result table: scripts/screenshots.sh).
    if (parser.isSet(runIt))
      QObject::connect(window.experiment(), &robian::ExperimentPanel::finished, &window,
                       [&window, grab](bool) { QTimer::singleShot(300, &window, grab); });
  }
  if (parser.isSet(runIt) && !parser.isSet(report)) {
    if (const QString error = window.runExperiment(); !error.isEmpty()) {
      std::fprintf(stderr, "robian-workbench: %s\n", qPrintable(error));
      return 1;
    }
  }
  if (parser.isSet(report)) {
    window.setPromptOnClose(false);
    QObject::connect(window.experiment(), &robian::ExperimentPanel::finished, &window, [&](bool ok) {
      const QString path = parser.value(report);
      if (!ok) {
        std::fprintf(stderr, "robian-workbench: the experiment ended without a report\n");
        status = 1;
      } else if (const QString error = window.saveReportTo(path); !error.isEmpty()) {
        std::fprintf(stderr, "robian-workbench: %s\n", qPrintable(error));
        status = 1;
      }
      window.close();
    });
    if (const QString error = window.runExperiment(); !error.isEmpty()) {
      std::fprintf(stderr, "robian-workbench: %s\n", qPrintable(error));
      return 1;
    }
  }
  const int code = app.exec();
  return status != 0 ? status : code;
}
