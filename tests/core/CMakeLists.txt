# Core tests: no window, no device. Every tst_*.cpp here is a Qt Test suite linked to delta::core.
# tst_job_time compares the estimate with the firmware itself (the host build, delta_sim).
file(GLOB core_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tst_*.cpp)
foreach(src ${core_tests})
  get_filename_component(name ${src} NAME_WE)
  if(name STREQUAL "tst_job_time")
    if(TARGET delta_sim)
      delta_add_qtest(${src} LIBS delta::core delta_sim)
    endif()
    continue()
  endif()
  delta_add_qtest(${src} LIBS delta::core)
endforeach()
