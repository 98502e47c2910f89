# Cross build of the Arduino Due firmware (arm-none-eabi-gcc, newlib-nano): delta_due.elf/.bin, size check, `flash` with bossac.
# Configure with -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/arm-none-eabi.cmake (tools/build-firmware does).
cmake_minimum_required(VERSION 3.25)
project(delta_due C CXX)
if(NOT CMAKE_SYSTEM_PROCESSOR STREQUAL "arm")
  message(FATAL_ERROR "configure with -DCMAKE_TOOLCHAIN_FILE=<repo>/cmake/toolchains/arm-none-eabi.cmake")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
include(../board_common.cmake)
option(DELTA_DUE_TICK_CYCLES "Time the control tick with the DWT cycle counter and report it" OFF)

add_executable(delta_due startup.cpp main.cpp due_hal.cpp)
delta_board_firmware(delta_due)
target_compile_definitions(delta_due PRIVATE DELTA_DUE_TICK_CYCLES=$<BOOL:${DELTA_DUE_TICK_CYCLES}>)
target_link_options(delta_due PRIVATE -T${CMAKE_CURRENT_SOURCE_DIR}/sam3x8e.ld)
target_link_libraries(delta_due PRIVATE m)  # linked through the C driver (toolchain file): libm by hand
set_target_properties(delta_due PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sam3x8e.ld)
# SAM3X8E: 512 KiB flash (1 KiB of it for settings), 96 KiB SRAM; the linker script already
# reserves the 8 KiB stack inside RAM, so nothing more is required here.
delta_board_size_check(delta_due 523264 98304 0)

add_custom_command(TARGET delta_due POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:delta_due> delta_due.bin
  BYPRODUCTS delta_due.bin VERBATIM)

# Flashing through the programming port: a 1200-baud open/close makes the 16U2 erase the chip
# and start the ROM bootloader (SAM-BA), then bossac writes, verifies, sets boot-from-flash and
# resets. Not run by the build.
set(DELTA_FLASH_PORT /dev/ttyACM0 CACHE STRING "Serial port of the board for `flash`")
get_filename_component(_delta_port_name ${DELTA_FLASH_PORT} NAME)
add_custom_target(flash
  COMMAND stty -F ${DELTA_FLASH_PORT} 1200
  COMMAND sleep 1
  COMMAND bossac --port=${_delta_port_name} -U false -e -w -v -b delta_due.bin -R
  DEPENDS delta_due WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} VERBATIM USES_TERMINAL)
