# The workbench's widgets: oscilloscope, task-timing lanes, network view, learning curve (Qt 6 + Qwt).
# They read telemetry and parameters, never the runtime.
robian_library(robian_widgets
  learning_curve.cc learning_curve.h network_view.cc network_view.h plot_export.cc plot_export.h robot_view.cc
  robot_view.h scope.cc scope.h
  timing_lanes.cc timing_lanes.h wheel_guard.cc wheel_guard.h
  PUBLIC robian_engine robian_telemetry Qwt::Qwt Qt6::Widgets PRIVATE Qt6::Svg)
set_target_properties(robian_widgets PROPERTIES AUTOMOC ON)
