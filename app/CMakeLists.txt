# The headless command-line tool.
add_executable(robian robian/main.cc robian/grad_command.cc robian/init_command.cc robian/run_command.cc)
target_include_directories(robian PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(robian PRIVATE robian_engine robian_runtime CLI11::CLI11 nlohmann_json::nlohmann_json robian_warnings)
