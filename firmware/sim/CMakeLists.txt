# firmware/sim/: the simulator: the host Hal over the simulated plant, the in-process SimulatedRobot
# (delta_sim = firmware core + host Hal + plant) and the `deltasim` executable that serves the
# protocol on a pseudo-terminal or stdin/stdout.
add_library(delta_sim STATIC host_hal.cpp simulated_robot.cpp)
add_library(delta::sim ALIAS delta_sim)
target_include_directories(delta_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(delta_sim PUBLIC delta_firmware_core delta::plant)
delta_target_defaults(delta_sim)

add_executable(deltasim deltasim_main.cpp)
target_link_libraries(deltasim PRIVATE delta_sim)
delta_target_defaults(deltasim)
set_target_properties(deltasim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
install(TARGETS deltasim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/plant DESTINATION ${CMAKE_INSTALL_DATADIR}/deltastudio)
