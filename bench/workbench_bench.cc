// The workbench's display cost: one display-timer tick (drain the telemetry and replot the five
// oscilloscopes, the timing lanes and the status) with every ring full, while the engine runs
// at 1 kHz propagation (resources/experiments/realtime-1khz.json) on its own threads. Prints
// the tick's median and p99 and the frame rate they allow (target: at least 30 fps), and the
// engine's P start lateness during the measurement. Run under Xvfb:
//   xvfb-run -a build/bench/workbench_bench
#include <QApplication>
#include <QElapsedTimer>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "app/workbench/main_window.h"
#include "widgets/scope.h"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  auto config = robian::load_experiment(ROBIAN_RESOURCES "/experiments/realtime-1khz.json");
  robian::MainWindow w(config);
  w.setPromptOnClose(false);
  w.resize(1400, 860);
  w.show();
  // Fill every ring, so that each replot draws as much as it ever will.
  for (robian::Scope* s : {w.forceScope(), w.outputScope(), w.costScope(), w.externalScope()})
    for (int c = 0; c < s->channelCount(); ++c)
      for (int i = 0; i < robian::Scope::kCapacity; ++i)
        s->append(c, -120.0 + i * 0.01, std::sin(i * 0.01 + c));
  w.start();
  robian::RecordStream<robian::TaskEvent>::Reader events(
      w.session().controller().streams().propagation_events);
  robian::TimingSummary engine;
  std::vector<double> ticks;
  QElapsedTimer clock;
  clock.start();
  while (clock.elapsed() < 10000) {
    QElapsedTimer tick;
    tick.start();
    w.drainTelemetry();
    QApplication::processEvents();  // the paint events the replots queued
    ticks.push_back(static_cast<double>(tick.nsecsElapsed()) * 1e-6);
    events.drain([&](const robian::TaskEvent& e) { engine.add(e); });
    while (tick.elapsed() < 33) QApplication::processEvents(QEventLoop::AllEvents, 5);
  }
  w.pause();
  std::sort(ticks.begin(), ticks.end());
  const double median = ticks[ticks.size() / 2], p99 = ticks[ticks.size() * 99 / 100];
  std::printf("display tick (drain + replot, full rings): median %.2f ms, p99 %.2f ms over %zu ticks\n",
              median, p99, ticks.size());
  std::printf("frame rate the tick allows: median %.0f fps, p99 %.0f fps (target >= 30)\n", 1000.0 / median,
              1000.0 / p99);
  const auto& counters = w.session().controller().counters();
  std::printf(
      "engine meanwhile: %llu propagations, %llu learning iterations; P start lateness p50 %.0f us, "
      "p99 %.0f us, max %.0f us; %llu late starts\n",
      static_cast<unsigned long long>(counters.propagations.load()),
      static_cast<unsigned long long>(counters.learning_iterations.load()),
      1e6 * engine.propagation_lateness.percentile(0.5), 1e6 * engine.propagation_lateness.percentile(0.99),
      1e6 * engine.propagation_lateness.max(),
      static_cast<unsigned long long>(engine.deadline_misses[static_cast<int>(robian::Task::kPropagation)]));
  return 0;
}
