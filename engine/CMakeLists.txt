# The numerical engine: C++20, Eigen and a JSON library; no Qt.
add_library(robian_engine STATIC
  ctrnn.cc
  error_signal.cc
  history.cc
  json_config.cc
  network_file.cc
  paper_loops.cc
  tdbptt.cc
  trajectory.cc)
target_include_directories(robian_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(robian_engine
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE robian_warnings)
target_link_libraries(robian_engine PUBLIC robian_tuning)
