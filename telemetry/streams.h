// The engine's telemetry as one hub: P's step samples and the learning task's samples, which the
// balance controller writes, and every task instance's event, which the scheduler running the
// tasks writes (runtime/schedulers.h). The controller owns it (BalanceController::streams()), so
// that it lives as long as the controller does: a session's for the session's life, across its
// Stops. Broadcast rings: each reader follows at its own pace, a slow one loses the oldest
// records and never blocks a writer.
#pragma once

#include "telemetry/lockfree.h"
#include "telemetry/telemetry.h"

namespace robian {

struct EngineStreams {
  RecordStream<StepSample> samples{1 << 14};
  RecordStream<LearnSample> learn_samples{1 << 12};
  RecordStream<TaskEvent> propagation_events{1 << 15};  // P
  RecordStream<TaskEvent> learning_events{1 << 13};     // A', A, B, C, D', D
};

}  // namespace robian
