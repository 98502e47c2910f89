# End-to-end tests: deltasim on a real pty, a real QSerialPort, the whole device layer; and a
# fault-injecting pty proxy between them (tests/support).
if(NOT TARGET deltasim)
  return()
endif()
file(GLOB e2e_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tst_*.cpp)
foreach(src ${e2e_tests})
  get_filename_component(name ${src} NAME_WE)
  delta_add_qtest(${src} LIBS delta::device delta_test_support TIMEOUT 240 LABELS pty)
  if(TARGET deltactl)
    target_compile_definitions(e2e_${name} PRIVATE DELTACTL_PATH="$<TARGET_FILE:deltactl>")
    add_dependencies(e2e_${name} deltactl)
  endif()
endforeach()
# Tests that run deltactl as a user would.
if(TARGET e2e_tst_deltactl_status AND TARGET deltactl)
  target_compile_definitions(e2e_tst_deltactl_status PRIVATE DELTACTL_PATH="$<TARGET_FILE:deltactl>")
  add_dependencies(e2e_tst_deltactl_status deltactl)
endif()
if(TARGET e2e_tst_exec_progress_e2e)
  target_compile_definitions(e2e_tst_exec_progress_e2e PRIVATE DELTA_JOBS_DIR="${PROJECT_SOURCE_DIR}/resources/jobs")
  # ~1 100 s of simulated time for the 2 000 moves: ~95 s of wall time on a loaded machine.
  set_tests_properties(e2e/tst_exec_progress_e2e PROPERTIES TIMEOUT 900)
endif()
# The feed hold's test runs the thesis drawing job (also through deltactl).
if(TARGET e2e_tst_feed_hold_e2e)
  target_compile_definitions(e2e_tst_feed_hold_e2e PRIVATE DELTA_JOBS_DIR="${PROJECT_SOURCE_DIR}/resources/jobs")
endif()
# The job time estimate against deltasim's simulated time for the thesis jobs and a 2 000-move job
# (about 470 s of simulated time at --speed 4: some 2.5 minutes on the loaded 2-core machine).
if(TARGET e2e_tst_job_time_e2e)
  target_compile_definitions(e2e_tst_job_time_e2e PRIVATE DELTA_JOBS_DIR="${PROJECT_SOURCE_DIR}/resources/jobs")
  set_tests_properties(e2e/tst_job_time_e2e PROPERTIES TIMEOUT 900)
endif()
# The calibration run (about 30 moves at the firmware's 6 mm/s in simulated time) took 190 s on a
# loaded 2-core machine in the sanitizer build.
if(TEST e2e/tst_calibration_e2e)
  set_tests_properties(e2e/tst_calibration_e2e PROPERTIES TIMEOUT 600)
endif()
# The link tests run nine deltactl sessions, two of them cut off for 15-40 s each (143 s on the
# loaded 2-core machine).
# The wait bounds: a held job, a slow runner jog, a step capture after homing in real time (~20 s +
# 12 s + 10 s), a jog in real time: about 3 minutes on the loaded 2-core machine.
if(TEST e2e/tst_wait_bounds)
  set_tests_properties(e2e/tst_wait_bounds PROPERTIES TIMEOUT 480)
endif()
if(TEST e2e/tst_link_session)
  set_tests_properties(e2e/tst_link_session PROPERTIES TIMEOUT 480)
endif()
# The trace test runs the thesis drawing job traced (about 100 s of simulated time at --speed 10).
if(TARGET e2e_tst_trace_e2e)
  target_compile_definitions(e2e_tst_trace_e2e PRIVATE DELTA_JOBS_DIR="${PROJECT_SOURCE_DIR}/resources/jobs")
  set_tests_properties(e2e/tst_trace_e2e PROPERTIES TIMEOUT 600)
endif()
if(TARGET e2e_tst_cam_corpus_e2e)
  target_compile_definitions(e2e_tst_cam_corpus_e2e PRIVATE DELTA_CAM_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/data/cam")
  set_tests_properties(e2e/tst_cam_corpus_e2e PROPERTIES TIMEOUT 900)
endif()
