# tests/support: what the e2e, fil, device and ui tests share. delta_test_support: deltasim on a pty
# (DeltasimProcess), a RobotSession connected over it (SimSession, connectSession, settled, homeAndSettle), a
# fault-injecting pty proxy (PtyFaultProxy), deltactl run as a user would (DeltactlProcess) and a stock Marlin
# delta replayed from its transcript on a pty (ScriptedFirmware, tests/data/marlin).
# delta_test_support_ui: the studio window on the in-process simulated robot (StudioWindow).
if(TARGET deltasim)
  set(support_sources deltasim_process.cpp sim_session.cpp pty_fault_proxy.cpp scripted_firmware.cpp)
  if(TARGET deltactl)
    list(APPEND support_sources deltactl_process.cpp)
  endif()
  add_library(delta_test_support STATIC ${support_sources})
  target_include_directories(delta_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(delta_test_support PUBLIC delta::device Qt6::Test)
  delta_target_defaults(delta_test_support)
  target_compile_definitions(delta_test_support PRIVATE DELTASIM_PATH="$<TARGET_FILE:deltasim>"
                             DELTA_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
  add_dependencies(delta_test_support deltasim)
  if(TARGET deltactl)
    target_compile_definitions(delta_test_support PRIVATE DELTACTL_PATH="$<TARGET_FILE:deltactl>")
    add_dependencies(delta_test_support deltactl)
  endif()
endif()

if(TARGET delta::ui)
  add_library(delta_test_support_ui STATIC studio_window.cpp)
  target_include_directories(delta_test_support_ui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(delta_test_support_ui PUBLIC delta::ui)
  delta_target_defaults(delta_test_support_ui)
endif()
