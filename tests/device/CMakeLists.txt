# Device tests: framing, the line protocol client, the session and the job streamer, against the
# in-process simulated robot (the real firmware core and plant) where it is built.
file(GLOB device_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tst_*.cpp)
foreach(src ${device_tests})
  delta_add_qtest(${src} LIBS delta::device TIMEOUT 120)
endforeach()
