# firmware/: the portable core (command parser, queue, planner, PID, homing, safety, reports), the HAL
# interface, and the board builds. The core includes only core/portable and its own code.

add_library(delta_firmware_core STATIC
  core/autotune.cpp
  core/capture.cpp
  core/commands.cpp
  core/firmware.cpp
  core/fixed_ik.cpp
  core/homing.cpp
  core/line_framer.cpp
  core/line_input.cpp
  core/output.cpp
  core/pid.cpp
  core/pid_avr.cpp
  core/planner.cpp
  core/safety.cpp
  core/settings.cpp
  core/text.cpp
  core/trace.cpp)
add_library(delta::firmware_core ALIAS delta_firmware_core)
target_include_directories(delta_firmware_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(delta_firmware_core PUBLIC delta::portable)
# The same sources build with avr-gcc 5.4 (C++14) and without exceptions/RTTI on the boards.
target_compile_options(delta_firmware_core PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-exceptions -fno-rtti>)
delta_target_defaults(delta_firmware_core)

# The simulator (not a board): the core on the plant model, in process and as deltasim.
add_subdirectory(sim)

# Cross builds of the real boards and the simavr firmware-in-the-loop harness (firmware/boards/CMakeLists.txt).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/boards/CMakeLists.txt)
  add_subdirectory(boards)
endif()
