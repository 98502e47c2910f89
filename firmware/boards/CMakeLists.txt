# The board builds inside the host build: cross-compiles boards/mega2560 and boards/due as external projects,
# builds the simavr firmware-in-the-loop harness, and registers the size checks as tests.
include(ExternalProject)

find_program(DELTA_AVR_GXX avr-g++)
find_program(DELTA_ARM_GXX arm-none-eabi-g++)
find_path(DELTA_SIMAVR_INCLUDE_DIR sim_avr.h PATH_SUFFIXES simavr)
find_library(DELTA_SIMAVR_LIB simavr)
find_library(DELTA_SIMAVR_PARTS_LIB simavrparts)
find_library(DELTA_ELF_LIB elf)

set(_delta_boards_default OFF)
if(DELTA_AVR_GXX AND DELTA_ARM_GXX)
  set(_delta_boards_default ON)
endif()
option(DELTA_BUILD_BOARDS "Cross-compile the Mega 2560 and Due firmware (needs gcc-avr, gcc-arm-none-eabi)" ${_delta_boards_default})
if(NOT DELTA_BUILD_BOARDS)
  message(STATUS "boards: not built (DELTA_BUILD_BOARDS=OFF or cross compilers missing; see tools/debian-packages.txt)")
  return()
endif()

# The firmware core once it exists, else the HAL bring-up app.
set(_delta_app bringup)
if(EXISTS ${PROJECT_SOURCE_DIR}/firmware/core/firmware.h)
  set(_delta_app core)
endif()

set(DELTA_BOARDS_BINARY_DIR ${PROJECT_BINARY_DIR}/boards)
function(delta_add_board name source toolchain app)
  ExternalProject_Add(board_${name}
    SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/${source}
    BINARY_DIR ${DELTA_BOARDS_BINARY_DIR}/${name}
    CMAKE_ARGS -G Ninja
               -DCMAKE_TOOLCHAIN_FILE=${PROJECT_SOURCE_DIR}/cmake/toolchains/${toolchain}
               -DCMAKE_BUILD_TYPE=Release
               -DDELTA_WERROR=${DELTA_WERROR}
               -DDELTA_BOARD_APP=${app}
    BUILD_ALWAYS ON
    INSTALL_COMMAND ""
    USES_TERMINAL_BUILD ON)
endfunction()

delta_add_board(mega2560 mega2560 avr-gcc.cmake ${_delta_app})
delta_add_board(mega2560_bringup mega2560 avr-gcc.cmake bringup)
delta_add_board(due due arm-none-eabi.cmake ${_delta_app})
set(DELTA_MEGA_ELF ${DELTA_BOARDS_BINARY_DIR}/mega2560/delta_mega2560.elf)
set(DELTA_MEGA_BRINGUP_ELF ${DELTA_BOARDS_BINARY_DIR}/mega2560_bringup/delta_mega2560.elf)
set(DELTA_DUE_ELF ${DELTA_BOARDS_BINARY_DIR}/due/delta_due.elf)
# For tests/fil (a sibling directory): cache entries, not parent-scope variables.
set(DELTA_MEGA_ELF_PATH ${DELTA_MEGA_ELF} CACHE INTERNAL "Mega 2560 firmware built by board_mega2560")
set(DELTA_MEGA_BRINGUP_ELF_PATH ${DELTA_MEGA_BRINGUP_ELF} CACHE INTERNAL "Mega 2560 bring-up firmware")

if(DELTA_BUILD_TESTS)
  # The same check the board builds run after linking, as tests: CI shows flash/RAM against the
  # chip and fails when a board does not fit.
  add_test(NAME boards/size_mega2560 COMMAND ${CMAKE_COMMAND} -DSIZE_TOOL=avr-size -DELF=${DELTA_MEGA_ELF}
           -DFLASH=253952 -DRAM=8192 -DSTACK=1024 -DNAME=mega2560 -P ${CMAKE_CURRENT_SOURCE_DIR}/size_check.cmake)
  add_test(NAME boards/size_due COMMAND ${CMAKE_COMMAND} -DSIZE_TOOL=arm-none-eabi-size -DELF=${DELTA_DUE_ELF}
           -DFLASH=524288 -DRAM=98304 -DSTACK=0 -DNAME=due -P ${CMAKE_CURRENT_SOURCE_DIR}/size_check.cmake)
  set_tests_properties(boards/size_mega2560 boards/size_due PROPERTIES LABELS "boards" TIMEOUT 60)
endif()

if(DELTA_SIMAVR_INCLUDE_DIR AND DELTA_SIMAVR_LIB AND DELTA_SIMAVR_PARTS_LIB AND DELTA_ELF_LIB AND TARGET delta_plant)
  set(DELTA_SIMAVR_LIBRARIES ${DELTA_SIMAVR_PARTS_LIB} ${DELTA_SIMAVR_LIB} ${DELTA_ELF_LIB} pthread util)
  add_subdirectory(simavr)
  add_dependencies(delta_fil_mega board_mega2560 board_mega2560_bringup)
else()
  message(STATUS "boards: simavr harness not built (needs libsimavr-dev, libsimavrparts1, libelf-dev and delta_plant)")
endif()
