add_executable(engine_bench engine_bench.cc)
target_link_libraries(engine_bench PRIVATE robian_engine benchmark::benchmark robian_warnings)

add_executable(plant_bench plant_bench.cc)
target_link_libraries(plant_bench PRIVATE robian_plant benchmark::benchmark robian_warnings)
target_compile_definitions(plant_bench PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")
