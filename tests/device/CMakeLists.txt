# Device tests: framing, the line protocol client, the session and the job streamer, against the
# in-process simulated robot (the real firmware core and plant) where it is built, connected by tests/support's
# connectInProcess.
file(GLOB device_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tst_*.cpp)
foreach(src ${device_tests})
  delta_add_qtest(${src} LIBS delta::device delta_test_support TIMEOUT 120)
endforeach()
# The stock Marlin dialect against the scripted fake firmware on a pty (tests/support).
if(TARGET device_tst_marlin_dialect)
  if(TARGET delta_test_support)
    target_link_libraries(device_tst_marlin_dialect PRIVATE delta_test_support)
    set_tests_properties(device/tst_marlin_dialect PROPERTIES LABELS "device;pty")
  endif()
endif()
