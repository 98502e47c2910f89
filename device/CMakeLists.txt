# device/: transports, the line protocol client, the robot session, job streaming, port discovery,
# PID tuning (on the robot, or offline on the plant model), the accuracy test's measurement run.
add_library(delta_device STATIC
  frame.cpp
  transport.cpp
  serial_transport.cpp
  port_discovery.cpp
  dialect.cpp
  marlin_replies.cpp
  line_protocol.cpp
  robot_session.cpp
  robot_geometry.cpp
  job_source.cpp
  job_check.cpp
  job_wire.cpp
  job_events.cpp
  job_start.cpp
  job_streamer.cpp
  job_resume.cpp
  pid_tuning.cpp
  robot_pid_tuning.cpp
  measurement_run.cpp
  trace_recorder.cpp
)
add_library(delta::device ALIAS delta_device)
target_include_directories(delta_device PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(delta_device PUBLIC delta::core Qt6::Core Qt6::SerialPort)
delta_target_defaults(delta_device)

# The in-process simulated robot (firmware/sim: firmware core + plant) for the one transport that
# runs it, SimTransport (RobotSession's in-process connection): nothing else in device/ uses it.
if(TARGET delta_sim)
  target_sources(delta_device PRIVATE sim_transport.cpp)
  target_link_libraries(delta_device PRIVATE delta_sim)
  target_compile_definitions(delta_device PUBLIC DELTA_HAVE_SIM_ROBOT=1)
endif()
