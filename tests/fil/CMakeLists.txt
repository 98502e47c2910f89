# tests/fil/: firmware-in-the-loop. The same protocol scenario against deltasim and against the Mega 2560 .elf in
# simavr, and the Mega's timer allocation measured at its pins.
# The Mega's hand-written assembly against its C reference, in simavr (avr-g++ and simavr only, no harness):
# Pid::update's 16-bit path bit for bit (about 2 minutes) and the fixed-point IK's products and columnDrop.
find_program(DELTA_AVR_GXX avr-g++)
find_program(DELTA_SIMAVR_EXE simavr)
if(DELTA_AVR_GXX AND DELTA_SIMAVR_EXE)
  add_test(NAME fil/mega_pid_equivalence
           COMMAND ${PROJECT_SOURCE_DIR}/tools/mega-pid-equivalence ${CMAKE_CURRENT_BINARY_DIR}/mega-pid-eq)
  add_test(NAME fil/mega_fixed_ik_check
           COMMAND ${PROJECT_SOURCE_DIR}/tools/mega-fixed-ik-check ${CMAKE_CURRENT_BINARY_DIR}/mega-fixed-ik-check)
  set_tests_properties(fil/mega_pid_equivalence fil/mega_fixed_ik_check PROPERTIES LABELS fil TIMEOUT 600)
endif()

if(NOT TARGET delta_fil_mega OR NOT TARGET deltasim)
  message(STATUS "tests/fil: skipped (no simavr harness or no deltasim)")
  return()
endif()

delta_add_qtest(tst_fil_protocol.cpp LIBS delta::portable Qt6::Core delta_test_support TIMEOUT 900 LABELS fil)
target_compile_definitions(fil_tst_fil_protocol PRIVATE
  DELTA_FIL_EXE="$<TARGET_FILE:delta_fil_mega>"
  DELTA_MEGA_ELF="${DELTA_MEGA_ELF_PATH}")
add_dependencies(fil_tst_fil_protocol delta_fil_mega)

delta_add_qtest(tst_fil_timers.cpp LIBS Qt6::Core delta_test_support TIMEOUT 300 LABELS fil)
target_compile_definitions(fil_tst_fil_timers PRIVATE
  DELTA_FIL_EXE="$<TARGET_FILE:delta_fil_mega>"
  DELTA_MEGA_BRINGUP_ELF="${DELTA_MEGA_BRINGUP_ELF_PATH}")
add_dependencies(fil_tst_fil_timers delta_fil_mega)
