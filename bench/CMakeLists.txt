# bench/: see the folder's README in docs/architecture.md

# G-code parser/writer throughput (core/program); numbers in docs/performance.md.
find_package(benchmark REQUIRED)
add_executable(bench_gcode bench_gcode.cpp)
target_link_libraries(bench_gcode PRIVATE delta::core benchmark::benchmark)
delta_target_defaults(bench_gcode)
set_target_properties(bench_gcode PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
