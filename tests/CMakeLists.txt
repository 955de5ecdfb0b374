include(GoogleTest)

# robian_test(NAME SOURCES... [LIBS ...]): one GoogleTest executable, its cases registered with ctest.
function(robian_test name)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE robian_engine GTest::gtest GTest::gtest_main robian_warnings ${T_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

robian_test(engine_tests
  engine/ctrnn_test.cc
  engine/error_signal_test.cc
  engine/learning_test.cc
  engine/network_file_test.cc
  engine/tdbptt_test.cc
  engine/trajectory_test.cc)

# Counts every heap allocation, so it gets an executable of its own.
robian_test(engine_allocation_tests engine/allocation_test.cc)

robian_test(plant_tests plant/ode_torso_test.cc plant/pushes_test.cc plant/reference_controllers_test.cc
  LIBS robian_plant)
target_compile_definitions(plant_tests PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")

robian_test(plant_allocation_tests plant/allocation_test.cc LIBS robian_plant PkgConfig::ODE)

robian_test(app_tests app/grad_cli_test.cc LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(app_tests PRIVATE ROBIAN_CLI="$<TARGET_FILE:robian>")
add_dependencies(app_tests robian)

if(ROBIAN_BUILD_GUI)
  add_executable(qwt_render_test widgets/qwt_render_test.cc)
  set_target_properties(qwt_render_test PROPERTIES AUTOMOC ON)
  target_link_libraries(qwt_render_test PRIVATE Qwt::Qwt Qt6::Widgets Qt6::Test)
  add_test(NAME qwt_render_test COMMAND qwt_render_test)
  set_tests_properties(qwt_render_test PROPERTIES ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
endif()
