# Cross build of the Arduino Mega 2560 firmware (avr-gcc): delta_mega2560.elf/.hex, size check, `flash` with avrdude.
# Configure with -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/avr-gcc.cmake (tools/build-firmware does).
cmake_minimum_required(VERSION 3.25)
project(delta_mega2560 C CXX)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "GNU" OR NOT CMAKE_SYSTEM_PROCESSOR STREQUAL "avr")
  message(FATAL_ERROR "configure with -DCMAKE_TOOLCHAIN_FILE=<repo>/cmake/toolchains/avr-gcc.cmake")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
include(../board_common.cmake)

add_executable(delta_mega2560 main.cpp mega_hal.cpp)
delta_board_firmware(delta_mega2560)
# 8 KiB of SRAM, and avr-gcc keeps every string literal in it (about 3.3 KiB of the core's
# replies): smaller buffers than the core's defaults. The step-response capture (14 bytes a
# sample) is the largest block; M1101 R<decimation> stretches its 64 samples over longer steps.
# The emulator measured about 1 KiB of stack at most (docs/performance.md). The receive ring
# (a power of two: the RX interrupt's index wrap stays a mask) is what a host may keep in flight
# beyond the 4 command slots (Cap:RX_BUFFER); 256 bytes still leave ~400 bytes over the stack's 1 KiB.
set(DELTA_MEGA_CAPTURE_SAMPLES 64 CACHE STRING "Step-response samples the Mega keeps")
# The control tick at 1 kHz, as on the other boards. It fits the ATmega2560 (no FPU) because
# the PID and the set points are integers and the planner and IK run at a servo rate of 1 kHz / 8,
# spread one piece per tick, with the set points interpolated in between (firmware.cpp tickRun,
# docs/performance.md for the measured cycles).
# (A new name: build trees configured before keep DELTA_MEGA_CONTROL_RATE_HZ = 500 in their cache.)
set(DELTA_MEGA_TICK_RATE_HZ 1000 CACHE STRING "Control tick rate on the Mega [Hz]")
# The trace (M1109): each sample costs the tick its copy (~150 cycles) and the UART's transmit
# interrupts that preempt the tick while its ~30 bytes go out; tools/mega-tick-cycles --trace HZ
# measured the moving mean at 3967 cycles without it, 3998 at 25 Hz, 4009 at 40 Hz, 4015 at 50 Hz,
# 4117 at 200 Hz (budget 4000): the Mega refuses more than 25 Hz (Error:M1109: S must be 0..25).
set(DELTA_MEGA_TRACE_MAX_HZ 25 CACHE STRING "Highest trace rate the Mega takes (M1109 S) [Hz]")
set(DELTA_MEGA_IK_DIVIDER 8 CACHE STRING "IK every this many ticks on the Mega (factory default of M1105 I)")
target_compile_definitions(delta_mega2560 PRIVATE
  DELTA_CONTROL_RATE_HZ=${DELTA_MEGA_TICK_RATE_HZ}
  DELTA_FW_DEFAULT_IK_DIVIDER=${DELTA_MEGA_IK_DIVIDER}
  DELTA_FW_CAPTURE_SAMPLES=${DELTA_MEGA_CAPTURE_SAMPLES}
  DELTA_FW_RX_BUFFER=256
  DELTA_FW_PLANNER_SLOTS=6
  DELTA_FW_TX_BUFFER=256
  DELTA_FW_TRACE_SLOTS=2
  DELTA_FW_TRACE_MAX_HZ=${DELTA_MEGA_TRACE_MAX_HZ})
# ATmega2560: 256 KiB flash of which the Arduino bootloader keeps 8 KiB; 8 KiB SRAM, of which
# 1 KiB is kept for the stack (the control tick and the interrupts nested in it).
delta_board_size_check(delta_mega2560 253952 8192 1024)

add_custom_command(TARGET delta_mega2560 POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O ihex -R .eeprom $<TARGET_FILE:delta_mega2560> delta_mega2560.hex
  BYPRODUCTS delta_mega2560.hex VERBATIM)

# Flashing through the board's bootloader (stk500v2, "wiring" in avrdude): not run by the build.
set(DELTA_FLASH_PORT /dev/ttyACM0 CACHE STRING "Serial port of the board for `flash`")
add_custom_target(flash
  COMMAND avrdude -p atmega2560 -c wiring -P ${DELTA_FLASH_PORT} -b 115200 -D
          -U flash:w:delta_mega2560.hex:i
  DEPENDS delta_mega2560 WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} VERBATIM USES_TERMINAL)

# The PID at -O3 (the rest stays -Os): at -O2 about 100 cycles a tick less than -Os for 0.6 KiB of
# flash, -O3 some 20 less again for the same flash; firmware.cpp at -O2 made the tick slower
# (docs/performance.md, "Control tick on the ATmega2560").
set_source_files_properties("${DELTA_REPO_ROOT}/firmware/core/pid.cpp" PROPERTIES COMPILE_OPTIONS "-O3")
# The fixed-point IK (the tick's servo-rate samples) at -O1: as fast as -O2 here and a 10-byte smaller stack
# frame (the tick's deepest path runs through it; -Os is slower; docs/performance.md).
set_source_files_properties("${DELTA_REPO_ROOT}/firmware/core/fixed_ik.cpp" PROPERTIES COMPILE_OPTIONS "-O1")
