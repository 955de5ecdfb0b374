include(GoogleTest)

# Labels (docs/testing.md), so that `ctest -L` picks a kind and `-LE` skips one: unit, results
# (the experiment's claims), link, realtime, gui, cli, sweep, install, architecture, sanitizer (and
# fuzz, in the sanitizer tree), and long (minutes each: the sanitizer trees and the link
# experiment), which the README's test command leaves out and `ctest -L long` runs.

# robian_test(NAME SOURCES... [LIBS ...] [LABELS ...]): one GoogleTest executable, its cases
# registered with ctest (label unit unless told).
function(robian_test name)
  cmake_parse_arguments(T "" "" "LIBS;LABELS" ${ARGN})
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE robian_engine GTest::gtest GTest::gtest_main robian_warnings ${T_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}")
endfunction()

# The layers of docs/architecture.md on every include, its naming scheme on every header, and the
# repository's .clang-format.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME architecture_layers COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/architecture/layers_test.py
         ${PROJECT_SOURCE_DIR})
add_test(NAME architecture_naming COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/architecture/naming_test.py
         ${PROJECT_SOURCE_DIR})
add_test(NAME clang_format COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/architecture/format_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(architecture_layers architecture_naming clang_format PROPERTIES LABELS architecture)
set_tests_properties(clang_format PROPERTIES SKIP_RETURN_CODE 77)

robian_test(engine_tests
  engine/closed_loop_test.cc
  engine/ctrnn_test.cc
  engine/learning_test.cc
  engine/network_file_test.cc
  engine/replay_test.cc
  engine/tdbptt_test.cc
  engine/trajectory_test.cc)

# Counts every heap allocation, so it gets an executable of its own.
robian_test(engine_allocation_tests engine/allocation_test.cc)

robian_test(plant_tests plant/ode_torso_test.cc plant/ode_biped_test.cc plant/pushes_test.cc reference/reference_controllers_test.cc
  reference/reflex_test.cc LIBS robian_reference)
target_compile_definitions(plant_tests PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")

robian_test(link_tests plant/link/link_protocol_test.cc plant/link/link_loopback_test.cc plant/link/link_session_test.cc plant/link/board_session_test.cc
  LIBS robian_link LABELS link)
target_compile_definitions(link_tests PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")

robian_test(link_fault_tests runtime/link_fault_test.cc LIBS robian_runtime LABELS link)
target_compile_definitions(link_fault_tests PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")

robian_test(plant_allocation_tests plant/allocation_test.cc LIBS robian_plant PkgConfig::ODE)

robian_test(runtime_tests runtime/runtime_test.cc runtime/balance_controller_test.cc runtime/experiment_file_test.cc
  runtime/experiment_keys_test.cc
  runtime/lockfree_test.cc
  runtime/session_test.cc runtime/clocked_plant_test.cc runtime/realtime_executor_test.cc
  runtime/stages_test.cc
  LIBS robian_runtime LABELS realtime)
target_compile_definitions(runtime_tests PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")

robian_test(identification_tests runtime/identification_test.cc runtime/trace_test.cc runtime/controller_parts_test.cc
  runtime/learning_record_test.cc base/enum_names_test.cc LIBS robian_runtime)
target_compile_definitions(identification_tests PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")

robian_test(experiment_tests runtime/experiment_result_test.cc runtime/reflex_experiment_test.cc
  runtime/closed_loop_experiment_test.cc runtime/replay_experiment_test.cc runtime/biped_experiment_test.cc
  LIBS robian_runtime LABELS results)
target_compile_definitions(experiment_tests PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")

robian_test(runtime_allocation_tests runtime/allocation_test.cc LIBS robian_runtime)

robian_test(app_tests app/grad_cli_test.cc app/run_cli_test.cc LIBS nlohmann_json::nlohmann_json LABELS cli)
target_compile_definitions(app_tests PRIVATE ROBIAN_CLI="$<TARGET_FILE:robian>" ROBIAN_TESTS="${PROJECT_SOURCE_DIR}/tests")
add_dependencies(app_tests robian)

robian_test(sweep_tests app/sweep/grid_test.cc LIBS robian_sweep)
target_compile_definitions(sweep_tests PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")

# robian sweep end to end: the local backend (GNU parallel), and a real single-node Slurm (as root).
add_test(NAME local_sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep/local_sweep_test.sh $<TARGET_FILE:robian>
         ${PROJECT_SOURCE_DIR})
add_test(NAME slurm_sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep/slurm_sweep_test.sh $<TARGET_FILE:robian>
         ${PROJECT_SOURCE_DIR})
set_tests_properties(local_sweep slurm_sweep PROPERTIES TIMEOUT 600 COST 60 LABELS sweep)
set_tests_properties(slurm_sweep PROPERTIES SKIP_RETURN_CODE 77)

robian_test(board_stall_tests app/board_stall_test.cc LIBS robian_link LABELS link)
target_compile_definitions(board_stall_tests PRIVATE ROBIAN_BOARD="$<TARGET_FILE:robian-board>")
add_dependencies(board_stall_tests robian-board)

# The link experiment's result, end to end in real time (3.2 minutes): alone, since it shares the
# machine with nothing else of the suite, and not in the sanitizer tree, whose build is no real-time one.
if(NOT ROBIAN_SANITIZE)
  add_executable(link_experiment_tests app/link_experiment_test.cc)
  target_link_libraries(link_experiment_tests PRIVATE robian_link nlohmann_json::nlohmann_json GTest::gtest
                        GTest::gtest_main robian_warnings)
  target_include_directories(link_experiment_tests PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(link_experiment_tests PRIVATE ROBIAN_CLI="$<TARGET_FILE:robian>"
                             ROBIAN_BOARD="$<TARGET_FILE:robian-board>" ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")
  add_dependencies(link_experiment_tests robian robian-board)
  gtest_discover_tests(link_experiment_tests DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE TIMEOUT 900)
  # Two labels: gtest_discover_tests writes a list property's items as separate words, so they
  # are set by a file ctest reads after the discovered tests' own.
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/link_experiment_labels.cmake
       "set_tests_properties(LinkExperiment.SteersOverTheLinkWithinTwentyPercentOfLockstepOnEveryAxis "
       "PROPERTIES LABELS \"link;results;long\")\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/link_experiment_labels.cmake)
endif()

robian_test(board_cli_tests app/board_cli_test.cc LABELS cli)
target_compile_definitions(board_cli_tests PRIVATE ROBIAN_CLI="$<TARGET_FILE:robian-board>")
add_dependencies(board_cli_tests robian-board)

if(ROBIAN_BUILD_GUI)
  add_executable(qwt_render_test widgets/qwt_render_test.cc)
  set_target_properties(qwt_render_test PROPERTIES AUTOMOC ON)
  target_link_libraries(qwt_render_test PRIVATE Qwt::Qwt Qt6::Widgets Qt6::Test)
  add_test(NAME qwt_render_test COMMAND qwt_render_test)
  set_tests_properties(qwt_render_test PROPERTIES ENVIRONMENT "QT_QPA_PLATFORM=offscreen" LABELS gui)

  # The workbench under a real X display (Xvfb) when xvfb-run is there, offscreen otherwise.
  # robian-workbench's command line, on Qt's offscreen platform.
  robian_test(workbench_cli_tests app/workbench_cli_test.cc LABELS gui)
  target_compile_definitions(workbench_cli_tests PRIVATE ROBIAN_CLI="QT_QPA_PLATFORM=offscreen $<TARGET_FILE:robian-workbench>"
                                                         ROBIAN_WORKBENCH="$<TARGET_FILE:robian-workbench>"
                                                         ROBIAN_ROBIAN="$<TARGET_FILE:robian>" ROBIAN_TESTS="${PROJECT_SOURCE_DIR}/tests")
  target_link_libraries(workbench_cli_tests PRIVATE nlohmann_json::nlohmann_json)
  add_dependencies(workbench_cli_tests robian-workbench robian)

  find_program(XVFB_RUN xvfb-run)
  function(robian_workbench_test name source)
    add_executable(${name} ${source})
    set_target_properties(${name} PROPERTIES AUTOMOC ON)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")
    target_link_libraries(${name} PRIVATE robian_workbench Qt6::Test robian_warnings)
    if(XVFB_RUN)
      add_test(NAME ${name} COMMAND ${XVFB_RUN} -a -s "-screen 0 1600x1000x24" $<TARGET_FILE:${name}>)
    else()
      add_test(NAME ${name} COMMAND ${name})
      set_tests_properties(${name} PROPERTIES ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
    endif()
    set_tests_properties(${name} PROPERTIES TIMEOUT 300 LABELS gui)
  endfunction()
  robian_workbench_test(workbench_tests widgets/workbench_test.cc)
  robian_workbench_test(workbench_files_tests widgets/workbench_files_test.cc)
  robian_workbench_test(plots_tests widgets/plots_test.cc)
  robian_workbench_test(learning_tab_tests widgets/learning_tab_test.cc)
  robian_workbench_test(setup_tests widgets/setup_test.cc)
endif()

# The real-time engine again, every source built with ThreadSanitizer: the lock-free schemes and
# a 10 s real-time run must be free of data races. Its own executable, since a sanitizer build
# cannot share objects with the normal one, built in a tree of its own (build/sanitize-thread) by
# scripts/sanitizers.sh, so that neither the setup's build nor the test command pays for it.
option(ROBIAN_TSAN_TESTS "build and run the ThreadSanitizer tests" OFF)
if(ROBIAN_TSAN_TESTS)
  # Every source of the layers below the app, compiled again with the sanitizer.
  set(tsan_sources)
  foreach(layer base engine telemetry plant reference runtime)
    file(GLOB_RECURSE layer_sources ${PROJECT_SOURCE_DIR}/${layer}/*.cc)
    list(APPEND tsan_sources ${layer_sources})
  endforeach()
  add_executable(runtime_tsan_tests runtime/realtime_tsan_test.cc runtime/runtime_test.cc runtime/lockfree_test.cc
                 runtime/clocked_plant_test.cc runtime/session_test.cc runtime/stages_test.cc
                 runtime/realtime_executor_test.cc ${tsan_sources})
  target_compile_options(runtime_tsan_tests PRIVATE -fsanitize=thread -O1 -g)
  target_link_options(runtime_tsan_tests PRIVATE -fsanitize=thread)
  target_include_directories(runtime_tsan_tests PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(runtime_tsan_tests PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")
  target_link_libraries(runtime_tsan_tests PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json PkgConfig::ODE PkgConfig::SODIUM PkgConfig::IPOPT
                        Threads::Threads GTest::gtest GTest::gtest_main)
  add_test(NAME runtime_tsan_tests COMMAND runtime_tsan_tests)
  set_tests_properties(runtime_tsan_tests PROPERTIES
    ENVIRONMENT "TSAN_OPTIONS=halt_on_error=1:exitcode=66:second_deadlock_stack=1" TIMEOUT 600 LABELS "realtime;sanitizer")
endif()

# The libFuzzer targets, in the sanitizer tree (scripts/sanitizers.sh, run by the sanitizer_suite
# test below).
if(ROBIAN_FUZZERS)
  add_subdirectory(fuzz)
endif()

# The suite again, every target built with AddressSanitizer and UBSan by clang, the fuzzers, and
# the ThreadSanitizer build (docs/testing.md): trees of their own beside this one, run alone since
# they build. Label `long`, with the link experiment: the README's test command leaves them out,
# `ctest -L long` runs them.
option(ROBIAN_SANITIZER_SUITE "register the sanitizer trees (build/sanitize*) as the test sanitizer_suite" ON)
if(ROBIAN_SANITIZER_SUITE AND NOT ROBIAN_SANITIZE)
  add_test(NAME sanitizer_suite COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/sanitizers.sh ${PROJECT_BINARY_DIR}/sanitize)
  set_tests_properties(sanitizer_suite PROPERTIES RUN_SERIAL TRUE TIMEOUT 2400 LABELS "sanitizer;long")
endif()

# The install (cmake --install, a moved prefix), the man pages against --help, and the Debian
# package (cpack, dpkg into a throw-away root). They read the whole build tree, so the test command
# runs them after everything is built; they share the build tree's install manifest, hence the lock.
set(gui_flag 0)
if(ROBIAN_BUILD_GUI)
  set(gui_flag 1)
endif()
if(NOT ROBIAN_SANITIZE)  # a sanitizer build carries debug paths and is never installed
add_test(NAME install_tree COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh
         ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${gui_flag})
add_test(NAME man_pages COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/man_pages_test.sh
         ${PROJECT_SOURCE_DIR}/docs/man $<TARGET_FILE:robian> $<TARGET_FILE:robian-board>
         $<$<BOOL:${ROBIAN_BUILD_GUI}>:$<TARGET_FILE:robian-workbench>>)
add_test(NAME debian_package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/package_test.sh
         ${PROJECT_BINARY_DIR} ${gui_flag})
set_tests_properties(install_tree debian_package PROPERTIES RESOURCE_LOCK build_tree_install TIMEOUT 300)
set_tests_properties(install_tree man_pages debian_package PROPERTIES LABELS install)
endif()
