# Core tests: no window, no device. Every tst_*.cpp here is a Qt Test suite linked to delta::core.
file(GLOB core_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tst_*.cpp)
foreach(src ${core_tests})
  delta_add_qtest(${src} LIBS delta::core)
endforeach()
