# tests/: one Qt Test class per file, tests/<layer>/tst_<thing>.cpp, each its own executable and ctest test.

# delta_add_qtest(<source> LIBS <libs...> [LABELS <labels...>] [DISPLAY] [TIMEOUT <s>])
#   DISPLAY: the test needs a real X display (OpenGL, VTK): it runs under xvfb-run.
#   Otherwise it runs on Qt's offscreen platform.
function(delta_add_qtest source)
  cmake_parse_arguments(T "DISPLAY" "TIMEOUT" "LIBS;LABELS" ${ARGN})
  get_filename_component(name ${source} NAME_WE)
  get_filename_component(dir ${source} DIRECTORY)
  get_filename_component(layer ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  set(target ${layer}_${name})
  add_executable(${target} ${source})
  target_link_libraries(${target} PRIVATE ${T_LIBS} Qt6::Test)
  delta_target_defaults(${target})
  target_compile_definitions(${target} PRIVATE
    DELTA_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DELTA_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(T_DISPLAY)
    add_test(NAME ${layer}/${name}
             COMMAND xvfb-run -a -s "-screen 0 1600x1000x24" $<TARGET_FILE:${target}>)
    set(env "QT_QPA_PLATFORM=xcb")
  else()
    add_test(NAME ${layer}/${name} COMMAND ${target})
    set(env "QT_QPA_PLATFORM=offscreen")
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set_tests_properties(${layer}/${name} PROPERTIES
    ENVIRONMENT "${env}" TIMEOUT ${T_TIMEOUT} LABELS "${layer};${T_LABELS}")
endfunction()

# tests/support first: the libraries the layers' tests share.
add_subdirectory(support)
foreach(layer core firmware device ui e2e fil)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()
