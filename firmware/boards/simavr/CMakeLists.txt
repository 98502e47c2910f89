# delta-fil-mega: the firmware-in-the-loop harness (host program linking libsimavr and the plant model).
add_executable(delta_fil_mega fil_main.cpp mega_rig.cpp)
set_target_properties(delta_fil_mega PROPERTIES OUTPUT_NAME delta-fil-mega AUTOMOC OFF
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_include_directories(delta_fil_mega PRIVATE ${PROJECT_SOURCE_DIR})
target_include_directories(delta_fil_mega SYSTEM PRIVATE ${DELTA_SIMAVR_INCLUDE_DIR})
target_link_libraries(delta_fil_mega PRIVATE delta_plant ${DELTA_SIMAVR_LIBRARIES})
target_compile_definitions(delta_fil_mega PRIVATE DELTA_MEGA_ELF="${DELTA_MEGA_ELF}")
delta_target_defaults(delta_fil_mega)
install(TARGETS delta_fil_mega RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
