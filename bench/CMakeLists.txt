# bench/: benchmarks, run from a Release build; numbers go to docs/performance.md (and docs/deltasim.md).
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "Google Benchmark not found (Debian: libbenchmark-dev): its benchmarks are skipped")
endif()

if(benchmark_FOUND)
  # Kinematics (core/kinematics): scalar and batched IK/FK, segment check, workspace.
  add_executable(bench_kinematics bench_kinematics.cpp)
  target_link_libraries(bench_kinematics PRIVATE delta::core benchmark::benchmark)
  delta_target_defaults(bench_kinematics)
  set_target_properties(bench_kinematics PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

  # G-code parser/writer throughput (core/program).
  add_executable(bench_gcode bench_gcode.cpp)
  target_link_libraries(bench_gcode PRIVATE delta::core benchmark::benchmark)
  delta_target_defaults(bench_gcode)
  set_target_properties(bench_gcode PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

  # Contour error of a trace against a program (core/analysis): 120 000 samples × 10 000 segments.
  add_executable(bench_contour bench_contour.cpp)
  target_link_libraries(bench_contour PRIVATE delta::core benchmark::benchmark)
  delta_target_defaults(bench_contour)
  set_target_properties(bench_contour PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()

# The simulated robot (core/plant, firmware/sim): real-time factor and --instant throughput; numbers in docs/deltasim.md.
if(benchmark_FOUND AND TARGET delta_sim)
  add_executable(bench_deltasim bench_deltasim.cpp)
  target_link_libraries(bench_deltasim PRIVATE delta_sim benchmark::benchmark)
  delta_target_defaults(bench_deltasim)
  set_target_properties(bench_deltasim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()

# The 3D view (ui/view3d): a 1 M-segment job to the first frame, orbit frame rate at 1280×800.
# Needs an X display with OpenGL: run it under xvfb-run. Numbers in docs/performance.md.
if(TARGET delta::ui AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_view3d.cpp)
  add_executable(bench_view3d bench_view3d.cpp)
  target_link_libraries(bench_view3d PRIVATE delta::ui)
  delta_target_defaults(bench_view3d)
  set_target_properties(bench_view3d PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()

# Job streaming throughput over a paced deltasim pty (device/); numbers in docs/performance.md.
if(TARGET delta_device AND TARGET deltasim)
  add_executable(bench_streaming bench_streaming.cpp)
  target_link_libraries(bench_streaming PRIVATE delta::device)
  target_compile_definitions(bench_streaming PRIVATE DELTASIM_PATH="$<TARGET_FILE:deltasim>")
  add_dependencies(bench_streaming deltasim)
  delta_target_defaults(bench_streaming)
  set_target_properties(bench_streaming PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()
