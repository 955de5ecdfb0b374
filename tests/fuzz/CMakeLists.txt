# libFuzzer targets, one per parser, each with a seed corpus from resources/; ctest runs each for
# FUZZ_SECONDS with a scratch corpus in the build tree (libFuzzer writes new inputs only into the
# first directory it is given, never into resources/).
set(FUZZ_SECONDS 20 CACHE STRING "seconds each fuzz target runs under ctest")

# robian_fuzzer(NAME SOURCE SEEDS LIBS...)
function(robian_fuzzer name source seeds)
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARGN})
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  file(MAKE_DIRECTORY ${corpus})
  add_test(NAME ${name} COMMAND ${name} -max_total_time=${FUZZ_SECONDS} -seed=1 -timeout=10 -rss_limit_mb=4096
                                -print_final_stats=1 ${corpus} ${seeds})
  set_tests_properties(${name} PROPERTIES TIMEOUT 300 LABELS fuzz)
endfunction()

set(res ${PROJECT_SOURCE_DIR}/resources)
robian_fuzzer(link_decode_fuzz link_decode_fuzz.cc "" robian_link)
robian_fuzzer(board_session_fuzz board_session_fuzz.cc "" robian_link)
robian_fuzzer(network_file_fuzz network_file_fuzz.cc ${res}/networks robian_engine)
# The trajectory target's first byte is the network's shape: the sample (6 inputs, 3 outputs) with it.
set(trajectory_seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds/trajectory)
file(READ ${res}/trajectories/sample.csv sample_csv)
string(ASCII 21 shape_6_3)  # 1 + 21 % 8 = 6 inputs, 1 + (21 >> 3) % 4 = 3 outputs
file(WRITE ${trajectory_seeds}/sample "${shape_6_3}${sample_csv}")
robian_fuzzer(trajectory_csv_fuzz trajectory_csv_fuzz.cc ${trajectory_seeds} robian_engine)
robian_fuzzer(torso_config_fuzz torso_config_fuzz.cc ${res}/plant robian_plant)
robian_fuzzer(push_schedule_fuzz push_schedule_fuzz.cc ${res}/pushes robian_plant)
robian_fuzzer(experiment_fuzz experiment_fuzz.cc ${res}/experiments robian_runtime)
robian_fuzzer(sweep_grid_fuzz sweep_grid_fuzz.cc ${res}/sweeps robian_sweep)
