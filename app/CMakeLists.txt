# app/: composition only. deltactl (command line) and, with the GUI, deltastudio.
# deltactl is a dispatcher (deltactl_main.cpp) over command groups in app/deltactl/<group>_commands.cpp.
add_executable(deltactl
  deltactl_main.cpp
  deltactl/cli.cpp
  deltactl/kinematics_commands.cpp
  deltactl/contour_command.cpp)
target_link_libraries(deltactl PRIVATE delta::core Qt6::Core)
# Device commands (ports, home, jog, move, grip, status, settings: device_commands.cpp; run and pid in their own
# files) over what they share (device_context.*).
target_sources(deltactl PRIVATE deltactl/device_commands.cpp deltactl/device_context.cpp deltactl/run_command.cpp
                                deltactl/pid_command.cpp deltactl/signal_pipe.cpp
                                deltactl/robot_profile_command.cpp deltactl/run_trace.cpp)
target_link_libraries(deltactl PRIVATE delta::device)
target_compile_definitions(deltactl PRIVATE DELTACTL_DEVICE_COMMANDS=1)
# Calibration commands (calibration-plan, accuracy, calibrate): app/deltactl/calibration_commands.cpp.
target_sources(deltactl PRIVATE deltactl/calibration_commands.cpp)
target_compile_definitions(deltactl PRIVATE DELTACTL_CALIBRATION_COMMANDS=1)
delta_target_defaults(deltactl)
set_target_properties(deltactl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
install(TARGETS deltactl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# deltastudio: the window (ui/studio composes it), once delta_ui exists.
if(TARGET delta::ui)
  add_executable(deltastudio deltastudio_main.cpp ${PROJECT_SOURCE_DIR}/resources/deltastudio.qrc)
  set_target_properties(deltastudio PROPERTIES AUTORCC ON RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_libraries(deltastudio PRIVATE delta::ui)
  target_compile_definitions(deltastudio PRIVATE DELTA_VERSION="${PROJECT_VERSION}")
  delta_target_defaults(deltastudio)
  install(TARGETS deltastudio RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
