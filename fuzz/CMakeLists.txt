# fuzz/: libFuzzer targets, built with clang (ASan + UBSan) apart from the main gcc build.
#
# Two roles. Included from the main project (add_subdirectory(fuzz)), it only registers the ctest
# test fuzz/run (label fuzz), which runs tools/fuzz. Configured on its own with clang (tools/fuzz:
# cmake -S fuzz -B build/fuzz -DCMAKE_CXX_COMPILER=clang++), it builds the targets. Adding a
# target is one delta_add_fuzzer() line here and a seed folder fuzz/corpus/<target>/ (fuzz/README.md).
if(NOT CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  add_test(NAME fuzz/run COMMAND ${PROJECT_SOURCE_DIR}/tools/fuzz)
  # A fixed seed and a fixed number of inputs per target: CI replays the same exploration on any
  # machine (a time bound let a faster CI machine reach inputs this one never tried), so a crash it
  # finds is found again here. `tools/fuzz` by hand explores by time with a new seed each run.
  set_tests_properties(fuzz/run PROPERTIES LABELS fuzz TIMEOUT 1800 RUN_SERIAL TRUE
                       ENVIRONMENT "DELTA_FUZZ_SEED=1;DELTA_FUZZ_RUNS=150000")
  return()
endif()

cmake_minimum_required(VERSION 3.25)
project(DeltaFuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "fuzz/ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ (tools/fuzz does)")
endif()
get_filename_component(DELTA_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)

set(DELTA_FUZZ_SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

# Project code under test: compiled with the sanitizers and libFuzzer's coverage, not its main().
add_library(delta_fuzz_program STATIC
  ${DELTA_ROOT}/core/program/program.cpp
  ${DELTA_ROOT}/core/base/number_format.cpp
  ${DELTA_ROOT}/core/program/gcode_parser.cpp
  ${DELTA_ROOT}/core/program/gcode_writer.cpp
  ${DELTA_ROOT}/core/program/sketch.cpp
  ${DELTA_ROOT}/core/program/svg_import.cpp)
target_include_directories(delta_fuzz_program PUBLIC ${DELTA_ROOT})
target_link_libraries(delta_fuzz_program PUBLIC Eigen3::Eigen)
target_compile_options(delta_fuzz_program PUBLIC ${DELTA_FUZZ_SANITIZE} PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(delta_fuzz_program PUBLIC -fsanitize=address,undefined)

# delta_add_fuzzer(<name> SOURCES <files...> [LIBS <libs...>]): one libFuzzer executable; its
# seeds are fuzz/corpus/<name>/, its past crashes fuzz/regressions/<name>/.
function(delta_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_include_directories(${name} PRIVATE ${DELTA_ROOT})
  target_compile_options(${name} PRIVATE ${DELTA_FUZZ_SANITIZE} -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  file(APPEND ${CMAKE_BINARY_DIR}/targets.txt "${name}\n")
endfunction()
file(WRITE ${CMAKE_BINARY_DIR}/targets.txt "")

delta_add_fuzzer(fuzz_gcode_parser SOURCES fuzz_gcode_parser.cpp LIBS delta_fuzz_program)
delta_add_fuzzer(fuzz_svg_import SOURCES fuzz_svg_import.cpp LIBS delta_fuzz_program)
# Every source of the firmware core, as the board builds take them (board_common.cmake): a list
# written out here fell behind when fixed_ik.cpp came and fuzz_fw_line stopped linking.
file(GLOB DELTA_FUZZ_FW_CORE CONFIGURE_DEPENDS ${DELTA_ROOT}/firmware/core/*.cpp)
delta_add_fuzzer(fuzz_fw_line SOURCES fuzz_fw_line.cpp ${DELTA_FUZZ_FW_CORE})
