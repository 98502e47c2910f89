# DeltaStudio: desktop app, device layer, kinematics core and firmware for a three-column linear delta robot.
cmake_minimum_required(VERSION 3.25)
# C is enabled because VTK 9.1's CMake config references MPI::MPI_C.
project(DeltaStudio VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Path sketching, jogging and PID tuning for a three-column linear delta robot")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

option(DELTA_BUILD_TESTS "Build the test suites" ON)
option(DELTA_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(DELTA_BUILD_GUI "Build the DeltaStudio window (Qt Widgets, Qt Charts, VTK)" ON)
option(DELTA_WERROR "Treat warnings in our own code as errors" OFF)
option(DELTA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DELTA_FUZZ_TESTS "Register the ctest test that runs tools/fuzz (clang libFuzzer targets in fuzz/)" ON)

# A compiler cache where one is installed (not required): rebuilds and other build trees of the
# same sources then reuse objects.
find_program(DELTA_CCACHE ccache)
if(DELTA_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${DELTA_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${DELTA_CCACHE})
endif()

include(DeltaWarnings)
include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Qt6 6.4 REQUIRED COMPONENTS Core SerialPort Test)
if(DELTA_BUILD_GUI)
  find_package(Qt6 6.4 REQUIRED COMPONENTS Gui Widgets Charts Svg)
endif()

set(CMAKE_AUTOMOC ON)

if(DELTA_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(core)
add_subdirectory(firmware)
add_subdirectory(device)
if(DELTA_BUILD_GUI)
  add_subdirectory(ui)
endif()
add_subdirectory(app)
if(TARGET delta::ui)
  add_subdirectory(tools/screenshot_tour) # a docs tool (tools/screenshots), not installed
endif()
add_subdirectory(resources)
if(DELTA_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(DELTA_BUILD_TESTS)
  add_subdirectory(tests)
  # The whole tree formatted as .clang-format says (a test, so tools/test and CI check it).
  add_test(NAME format/clang-format COMMAND ${PROJECT_SOURCE_DIR}/tools/check-format)
  set_tests_properties(format/clang-format PROPERTIES LABELS format TIMEOUT 300)
  if(DELTA_FUZZ_TESTS)
    add_subdirectory(fuzz)
  endif()
endif()

# Packaging (.deb with cpack); last, after every install() rule.
include(DeltaPackaging)
