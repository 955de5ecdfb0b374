# The workbench's widgets: oscilloscope, task-timing lanes, network view, learning curve (Qt 6 + Qwt).
add_library(robian_widgets STATIC scope.cc timing_lanes.cc network_view.cc learning_curve.cc)
set_target_properties(robian_widgets PROPERTIES AUTOMOC ON)
target_include_directories(robian_widgets PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(robian_widgets PUBLIC robian_runtime Qwt::Qwt Qt6::Widgets PRIVATE robian_warnings)
