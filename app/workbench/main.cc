// robian-workbench: the supervision GUI. With no arguments it opens on the ODE torso with the
// paper's settings, ready to Start.
//
//   robian-workbench [--config EXPERIMENT.json] [--start] [--references] [--screenshot FILE --after S]
//
// --start begins the experiment of §6 at once (demonstrations, checks); --screenshot saves a PNG of the
// window after S seconds and quits (the README's screenshot is made this way, on Xvfb).
#include <QApplication>
#include <QCommandLineParser>
#include <QFileInfo>
#include <QMessageBox>
#include <QPixmap>
#include <QTimer>
#include <cstdio>

#include "app/workbench/main_window.h"
#include "app/workbench/references_panel.h"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setApplicationName("robian-workbench");
  QCommandLineParser parser;
  parser.setApplicationDescription("ROBIAN Workbench: on-line learning of robot balance");
  parser.addHelpOption();
  QCommandLineOption config({"c", "config"}, "experiment file", "file",
                            ROBIAN_RESOURCES "/experiments/paper.json");
  QCommandLineOption start("start", "start the experiment at once");
  QCommandLineOption screenshot("screenshot", "save a PNG of the window and quit", "file");
  QCommandLineOption after("after", "seconds before --screenshot", "seconds", "5");
  QCommandLineOption pushAt("push-at", "with --screenshot: a +X push of 15 N this many seconds in",
                            "seconds");
  QCommandLineOption tab(
      "tab", "show this tab (0 oscilloscopes, 1 moments, 2 task timing, 3 network, 4 learning curve)",
      "index", "0");
  QCommandLineOption references("references", "compute the references (none, reflex, oracle) at once");
  parser.addOptions({config, start, screenshot, after, pushAt, tab, references});
  parser.process(app);

  robian::ExperimentConfig experiment;
  try {
    experiment = robian::load_experiment(parser.value(config).toStdString());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "robian-workbench: %s\n", e.what());
    return 1;
  }
  robian::MainWindow window(experiment);
  window.show();
  window.showTab(parser.value(tab).toInt());
  if (parser.isSet(start)) window.runExperiment();
  if (parser.isSet(references)) window.references()->compute();
  if (parser.isSet(screenshot)) {
    window.setPromptOnClose(false);
    bool ok = false;
    const double seconds = parser.value(after).toDouble(&ok);
    if (!ok || !(seconds >= 0)) {
      std::fprintf(stderr, "robian-workbench: --after %s: expected seconds\n",
                   qPrintable(parser.value(after)));
      return 2;
    }
    if (parser.isSet(pushAt))
      QTimer::singleShot(static_cast<int>(1000 * parser.value(pushAt).toDouble()), &window,
                         [&] { window.push(0, +1); });
    QTimer::singleShot(static_cast<int>(1000 * seconds), &window, [&] {
      const QString path = parser.value(screenshot);
      if (!window.grab().save(path))
        std::fprintf(stderr, "robian-workbench: cannot write %s\n", qPrintable(path));
      window.close();
    });
  }
  return app.exec();
}
