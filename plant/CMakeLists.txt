# The plant: its data types (Axis, Wrench, Command, Measurement), the Plant interface, the ODE
# torso and its client boards, torso files, push schedules. Qt-free; knows nothing of the engine.
robian_library(robian_plant
  balance.cc balance.h biped_config.cc biped_config.h client_board.h linear_loop.h ode_biped.cc ode_biped.h
  ode_torso.cc ode_torso.h plant.cc plant.h pushes.cc pushes.h r3p_trunk.cc r3p_trunk.h
  torso_config.cc torso_config.h
  PUBLIC robian_base
  PRIVATE PkgConfig::ODE)

# The board link (docs/link-protocol.md): the protocol, the link plant, the board emulator, UDP.
# The only user of libsodium.
robian_library(robian_link
  link/board_server.cc link/board_server.h link/board_session.cc link/board_session.h link/link_plant.cc link/link_plant.h link/link_key.cc link/link_protocol.cc
  link/link_protocol.h link/udp_socket.cc link/udp_socket.h
  PUBLIC robian_plant
  PRIVATE PkgConfig::SODIUM)
