add_executable(engine_bench engine_bench.cc)
target_link_libraries(engine_bench PRIVATE robian_engine benchmark::benchmark robian_warnings)

add_executable(plant_bench plant_bench.cc)
target_link_libraries(plant_bench PRIVATE robian_reference robian_link benchmark::benchmark robian_warnings)
target_compile_definitions(plant_bench PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")

if(ROBIAN_BUILD_GUI)
  add_executable(workbench_bench workbench_bench.cc)
  target_compile_definitions(workbench_bench PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")
  target_link_libraries(workbench_bench PRIVATE robian_workbench robian_warnings)
endif()

add_executable(link_bench link_bench.cc)
target_link_libraries(link_bench PRIVATE robian_link Threads::Threads robian_warnings)

add_executable(room_study room_study.cc)
target_link_libraries(room_study PRIVATE robian_runtime CLI11::CLI11 robian_warnings)

add_executable(link_flood_bench link_flood_bench.cc)
target_link_libraries(link_flood_bench PRIVATE robian_link Threads::Threads robian_warnings)

add_executable(replay_study replay_study.cc)
target_link_libraries(replay_study PRIVATE robian_runtime CLI11::CLI11 robian_warnings)

add_executable(toppling_boundary toppling_boundary.cc)
target_link_libraries(toppling_boundary PRIVATE robian_runtime CLI11::CLI11 robian_warnings)

add_executable(causal_balance causal_balance.cc)
target_link_libraries(causal_balance PRIVATE robian_runtime CLI11::CLI11 robian_warnings)
