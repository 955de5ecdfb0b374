# What every tool shares about its install: where its resources are, its version and commit
# (app/support/install_paths.h). The commit is written at every build, the file only when it changes.
set(build_info ${PROJECT_BINARY_DIR}/generated/app/support/build_info.h)
add_custom_target(robian_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DTEMPLATE=${CMAKE_CURRENT_SOURCE_DIR}/support/build_info.h.in -DOUTPUT=${build_info}
          -P ${PROJECT_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${build_info} VERBATIM)
robian_library(robian_app_support cli_status.h support/install_paths.cc support/install_paths.h support/provenance.cc
  support/provenance.h PUBLIC robian_engine nlohmann_json::nlohmann_json)
add_dependencies(robian_app_support robian_build_info)
target_include_directories(robian_app_support PRIVATE ${PROJECT_BINARY_DIR}/generated)

# Sweeps (docs/sweeps.md): grids, the point runner, the GNU parallel and Slurm backends, results.
robian_library(robian_sweep
  sweep/grid.cc sweep/grid.h sweep/process.cc sweep/process.h sweep/results.cc sweep/results.h sweep/sweep.cc
  sweep/sweep.h
  PUBLIC robian_runtime nlohmann_json::nlohmann_json
  PRIVATE robian_app_support)

# The headless command-line tool.
add_executable(robian robian/main.cc robian/grad_command.cc robian/init_command.cc robian/run_command.cc robian/settings_command.cc
               robian/sweep_command.cc)
target_include_directories(robian PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(robian PRIVATE robian_runtime robian_sweep robian_app_support
                      CLI11::CLI11 nlohmann_json::nlohmann_json robian_warnings)

# The supervision workbench: its window as a library (the GUI tests drive it), and the program.
if(ROBIAN_BUILD_GUI)
  robian_library(robian_workbench
    workbench/main_window.cc workbench/main_window_menus.cc workbench/main_window.h workbench/references_panel.cc workbench/references_panel.h
    workbench/control_panel.cc workbench/control_panel.h workbench/scopes_panel.cc workbench/scopes_panel.h
    workbench/learning_panel.cc workbench/learning_panel.h
    workbench/setup_panel.cc workbench/setup_more.cc workbench/setup_panel.h workbench/experiment_run.cc workbench/experiment_run.h
    workbench/status_text.cc workbench/status_text.h workbench/export_dialog.cc workbench/export_dialog.h
    workbench/experiment_panel.cc workbench/experiment_panel.h
    workbench/timing_panel.cc workbench/timing_panel.h workbench/workbench_model.cc workbench/workbench_model.h
    PUBLIC robian_runtime robian_widgets PRIVATE robian_app_support)
  set_target_properties(robian_workbench PROPERTIES AUTOMOC ON)
  add_executable(robian-workbench workbench/main.cc)
  target_link_libraries(robian-workbench PRIVATE robian_workbench robian_app_support robian_warnings)
  # Installed, it finds a private Qwt beside itself (cmake/packaging.cmake), wherever the prefix moves.
  set_target_properties(robian-workbench PROPERTIES INSTALL_RPATH "$ORIGIN/../${ROBIAN_PRIVATE_LIBDIR}")
  install(TARGETS robian-workbench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES workbench/robian-workbench.desktop DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
  install(FILES workbench/robian-workbench.svg DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps)
endif()

# The board emulator: the ODE torso behind the link protocol.
add_executable(robian-board board/main.cc)
target_include_directories(robian-board PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(robian-board PRIVATE robian_link robian_app_support CLI11::CLI11 robian_warnings)

install(TARGETS robian robian-board RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
