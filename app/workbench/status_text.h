// The workbench's read-outs of its session, in words: the Run box's line (running or stopped,
// learning or frozen, the stage and its clock), the status bar (plant time, P's rate, the
// learner's settings in use, the counters, the link, the guard, replay, warnings) and the
// learning tab's line (replay's counters in full). Made from the model alone, on the GUI thread.
#pragma once

#include <QString>

#include "app/workbench/workbench_model.h"

namespace robian {

struct StatusTexts {
  QString stage, status, learning;
};

// `loop_rate`: P's measured rate (Hz).
StatusTexts status_texts(const WorkbenchModel& model, double loop_rate);

}  // namespace robian
