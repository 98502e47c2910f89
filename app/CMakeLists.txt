# app/: composition only. deltactl (command line) and, with the GUI, deltastudio.
add_executable(deltactl deltactl_main.cpp)
target_link_libraries(deltactl PRIVATE delta::core Qt6::Core)
delta_target_defaults(deltactl)
set_target_properties(deltactl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
install(TARGETS deltactl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
