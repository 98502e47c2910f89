# UI tests. tst_*.cpp run on the offscreen platform; tst_*_gl.cpp need OpenGL (VTK) and run under xvfb-run.
if(NOT TARGET delta::ui)
  return()
endif()
file(GLOB ui_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tst_*.cpp)
foreach(src ${ui_tests})
  get_filename_component(name ${src} NAME_WE)
  if(name MATCHES "_gl$")
    delta_add_qtest(${src} LIBS delta::ui DISPLAY)
  else()
    delta_add_qtest(${src} LIBS delta::ui delta_test_support_ui)
  endif()
endforeach()

# Suites whose latest version has not yet passed a run on the project machine (issue 8 / 9 work
# finished under heavy load): built with everything else, run with `ctest -L unverified`, kept
# out of tools/test until they have passed once. Remove a name here once it has.
set(unverified_ui_tests)
foreach(t ${unverified_ui_tests})
  if(TEST ${t})
    set_tests_properties(${t} PROPERTIES LABELS "ui;unverified")
  endif()
endforeach()

# The robot-geometry offer runs against the scripted fake Marlin (tests/support).
if(TARGET ui_tst_robot_profile_offer AND TARGET delta_test_support)
  target_link_libraries(ui_tst_robot_profile_offer PRIVATE delta_test_support)
endif()
