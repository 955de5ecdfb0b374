# Telemetry: the lock-free rings and triple buffer, the samples and task events observers read,
# the reference curves. A leaf: the widgets use it without the runtime.
robian_library(robian_telemetry
  lockfree.h reference_curves.h streams.h telemetry.cc telemetry.h)
