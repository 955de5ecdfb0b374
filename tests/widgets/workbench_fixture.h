// What the workbench's QTest suites share: the experiment they open, a wait that lets the engine
// run and the display timer drain, and settings kept out of the user's own.
#pragma once

#include <QSettings>
#include <QTemporaryDir>
#include <QtTest/QtTest>

#include "runtime/experiment.h"

namespace robian::testing {

// The paper's experiment, without the sensor's noise (plots that tests read exactly).
inline ExperimentConfig workbench_config() {
  auto c = load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
  c.torso.sensor.force_noise_N = 0.0;
  return c;
}

// Lets the engine run and the display timer drain, for about `ms` of wall time.
inline void run_for(int ms) { QTest::qWait(ms); }

// The window's settings (recent networks) go into `dir`, never into the user's own.
inline bool use_settings_in(const QTemporaryDir& dir) {
  if (!dir.isValid()) return false;
  QSettings::setPath(QSettings::NativeFormat, QSettings::UserScope, dir.path());
  return true;
}

}  // namespace robian::testing
