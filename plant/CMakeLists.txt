# The plant layer: the plant interface and the ODE torso. Qt-free.
add_library(robian_plant STATIC
  board_server.cc
  dense_qp.cc
  link_plant.cc
  link_protocol.cc
  ode_torso.cc
  pushes.cc
  reference_controllers.cc
  reflex.cc
  torso_config.cc
  udp_socket.cc)
target_include_directories(robian_plant PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(robian_plant PUBLIC robian_engine PRIVATE PkgConfig::ODE PkgConfig::SODIUM PkgConfig::IPOPT nlohmann_json::nlohmann_json
                      robian_warnings)
