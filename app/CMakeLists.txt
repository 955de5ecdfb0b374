# The headless command-line tool.
add_executable(robian robian/main.cc robian/grad_command.cc robian/init_command.cc robian/run_command.cc)
target_include_directories(robian PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(robian PRIVATE robian_engine robian_runtime robian_plant CLI11::CLI11 nlohmann_json::nlohmann_json robian_warnings)

# The supervision workbench: its window as a library (the GUI tests drive it), and the program.
if(ROBIAN_BUILD_GUI)
  add_library(robian_workbench STATIC workbench/main_window.cc workbench/main_window.h
              workbench/references_panel.cc workbench/references_panel.h workbench/setup_panel.cc
              workbench/setup_panel.h)
  set_target_properties(robian_workbench PROPERTIES AUTOMOC ON)
  target_include_directories(robian_workbench PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(robian_workbench PUBLIC robian_widgets PRIVATE robian_warnings)
  add_executable(robian-workbench workbench/main.cc)
  target_compile_definitions(robian-workbench PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")
  target_link_libraries(robian-workbench PRIVATE robian_workbench robian_warnings)
endif()

# The board emulator: the ODE torso behind the link protocol.
add_executable(robian-board board/main.cc)
target_include_directories(robian-board PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(robian-board PRIVATE ROBIAN_RESOURCES="${PROJECT_SOURCE_DIR}/resources")
target_link_libraries(robian-board PRIVATE robian_plant CLI11::CLI11 robian_warnings)
