# Shared by the cross builds of firmware/boards/<board>: sources of the app (core or bring-up), warnings, size check, hex/bin.
get_filename_component(DELTA_REPO_ROOT "${CMAKE_CURRENT_LIST_DIR}/../.." ABSOLUTE)
set(DELTA_BOARDS_DIR "${CMAKE_CURRENT_LIST_DIR}")

option(DELTA_WERROR "Treat warnings as errors" OFF)
# core: the firmware core (firmware/core) behind the board; bringup: the HAL exerciser only.
set(DELTA_BOARD_APP core CACHE STRING "What runs on the board: core or bringup")
set_property(CACHE DELTA_BOARD_APP PROPERTY STRINGS core bringup)

# Adds the app's sources to <target> and the flags every board uses.
function(delta_board_firmware target)
  if(DELTA_BOARD_APP STREQUAL "core")
    if(NOT EXISTS "${DELTA_REPO_ROOT}/firmware/core/firmware.h")
      message(FATAL_ERROR "firmware/core/firmware.h not found: build with -DDELTA_BOARD_APP=bringup")
    endif()
    file(GLOB core_sources CONFIGURE_DEPENDS "${DELTA_REPO_ROOT}/firmware/core/*.cpp")
    target_sources(${target} PRIVATE ${core_sources} "${DELTA_BOARDS_DIR}/common/core_app.cpp")
  else()
    target_sources(${target} PRIVATE "${DELTA_BOARDS_DIR}/common/bringup_app.cpp")
  endif()
  target_sources(${target} PRIVATE "${DELTA_BOARDS_DIR}/common/cxx_support.cpp")
  target_include_directories(${target} PRIVATE "${DELTA_REPO_ROOT}")
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow
    $<$<COMPILE_LANGUAGE:CXX>:-std=gnu++14 -Wnon-virtual-dtor>
    $<$<BOOL:${DELTA_WERROR}>:-Werror>)
  target_link_options(${target} PRIVATE "-Wl,-Map=$<TARGET_FILE_DIR:${target}>/${target}.map")
  set_target_properties(${target} PROPERTIES SUFFIX ".elf")
endfunction()

# After each link: print flash and RAM use against the chip and fail the build when over.
#   flashBytes: program memory available to the firmware; ramBytes: SRAM; stackReserve: bytes
#   of RAM that must stay free beyond the static data (stack and interrupt frames).
function(delta_board_size_check target flashBytes ramBytes stackReserve)
  add_custom_command(TARGET ${target} POST_BUILD
    COMMAND ${CMAKE_COMMAND} -DSIZE_TOOL=${CMAKE_SIZE} -DELF=$<TARGET_FILE:${target}>
            -DFLASH=${flashBytes} -DRAM=${ramBytes} -DSTACK=${stackReserve} -DNAME=${target}
            -DREPORT=$<TARGET_FILE_DIR:${target}>/${target}.size.txt
            -P "${DELTA_BOARDS_DIR}/size_check.cmake"
    VERBATIM)
endfunction()
