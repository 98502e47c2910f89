# bench/: see the folder's README in docs/architecture.md

# G-code parser/writer throughput (core/program); numbers in docs/performance.md.
find_package(benchmark REQUIRED)
add_executable(bench_gcode bench_gcode.cpp)
target_link_libraries(bench_gcode PRIVATE delta::core benchmark::benchmark)
delta_target_defaults(bench_gcode)
set_target_properties(bench_gcode PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# The simulated robot (core/plant, firmware/boards/host): real-time factor and --instant throughput; numbers in docs/deltasim.md.
if(TARGET delta_firmware_host)
  add_executable(bench_deltasim bench_deltasim.cpp)
  target_link_libraries(bench_deltasim PRIVATE delta_firmware_host benchmark::benchmark)
  delta_target_defaults(bench_deltasim)
  set_target_properties(bench_deltasim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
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
