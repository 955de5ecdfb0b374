# The base: formatting, the strict JSON reader and file errors, atomic text files, the monotonic
# clock. Depends on nothing of ours.
robian_library(robian_base
  base/enum_names.h base/file_error.h base/format.h base/json_config.cc base/json_config.h base/monotonic_clock.h
  base/text_file.cc base/text_file.h
  PUBLIC nlohmann_json::nlohmann_json)

# The numerical engine: the CTRNN (eq. 5-8), TDBPTT (eq. 9-16, appendices A and B), network files,
# trajectories, the paper's loops. C++20 and Eigen; no Qt, no plant.
robian_library(robian_engine
  ctrnn.cc ctrnn.h history.cc history.h loop_model.h network_file.cc network_file.h paper_loops.cc
  paper_loops.h replay.cc replay.h tdbptt.cc tdbptt.h trajectory.cc trajectory.h
  PUBLIC robian_base Eigen3::Eigen)

# Telemetry: the lock-free rings and triple buffer, the samples and task events observers read,
# the reference curves. A leaf: the widgets use it without the runtime.
robian_library(robian_telemetry
  telemetry/lockfree.h telemetry/reference_curves.h telemetry/telemetry.cc telemetry/telemetry.h)

# The runtime joins engine and plant: error injection (eq. 4) and the balance controller's tasks,
# the schedulers, the torso on its own clock, the experiment and its references, the session a
# supervisor drives. Still no Qt.
find_package(Threads REQUIRED)
robian_library(robian_runtime
  runtime/balance_controller.cc runtime/balance_controller.h runtime/controller_config.cc runtime/controller_config.h
  runtime/controller_parts.cc runtime/controller_parts.h
  runtime/board_plant.cc runtime/board_plant.h
  runtime/clocked_plant.cc runtime/clocked_plant.h runtime/experiment.cc runtime/experiment.h
  runtime/experiment_file.cc runtime/experiment_report.cc runtime/identification.cc runtime/identification.h runtime/force_stats.h runtime/references.cc
  runtime/references.h runtime/schedulers.cc runtime/schedulers.h runtime/session.cc runtime/session.h
  runtime/stages.cc runtime/stages.h runtime/trace.cc runtime/trace.h
  PUBLIC robian_engine robian_plant robian_reference robian_link robian_telemetry Threads::Threads
         nlohmann_json::nlohmann_json)
