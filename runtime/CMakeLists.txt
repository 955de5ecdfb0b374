# The runtime joins engine and plant: error injection (eq. 4) and the balance controller's tasks,
# the schedulers, the torso on its own clock, the experiment and its references, the session a
# supervisor drives. Still no Qt.
find_package(Threads REQUIRED)
robian_library(robian_runtime
  balance_controller.cc balance_controller_guards.cc balance_controller_reset.cc balance_controller.h controller_config.cc controller_config.h
  controller_parts.cc controller_parts.h
  board_plant.cc board_plant.h
  clocked_plant.cc clocked_plant.h experiment.cc experiment.h experiment_config.h experiment_report.h
  experiment_file.cc experiment_keys.cc experiment_keys.h experiment_report.cc identification.cc identification.h force_stats.h references.cc
  realtime_executor.cc realtime_executor.h references.h scheduler_tick.h schedulers.cc schedulers.h session.cc session.h
  stages.cc stages.h trace.cc trace.h
  PUBLIC robian_engine robian_plant robian_reference robian_link robian_telemetry Threads::Threads
         nlohmann_json::nlohmann_json)
