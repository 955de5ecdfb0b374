# The numerical engine: C++20, Eigen and a JSON library; no Qt.
add_library(robian_engine STATIC
  ctrnn.cc
  error_signal.cc
  history.cc
  json_config.cc
  network_file.cc
  paper_loops.cc
  text_file.cc
  tdbptt.cc
  trajectory.cc)
target_include_directories(robian_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(robian_engine
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE robian_warnings)
target_link_libraries(robian_engine PUBLIC robian_tuning)

# The real-time engine: the balance controller's tasks, the two schedulers, telemetry and the
# paper's experiment. Drives a plant, so it sits above plant/; still no Qt.
find_package(Threads REQUIRED)
add_library(robian_runtime STATIC
  runtime/balance_controller.cc
  runtime/clocked_plant.cc
  runtime/experiment.cc
  runtime/experiment_file.cc
  runtime/references.cc
  runtime/schedulers.cc
  runtime/session.cc
  runtime/telemetry.cc)
target_include_directories(robian_runtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(robian_runtime PUBLIC robian_engine robian_plant Threads::Threads nlohmann_json::nlohmann_json PRIVATE robian_warnings)
