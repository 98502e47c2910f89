# core/: plain C++20 and Eigen. Robot profile, kinematics, programs and G-code, control models.
# Each subfolder adds its sources to delta_core with target_sources().

# The header-only set shared with the firmware: no heap, no exceptions, no Eigen.
add_library(delta_portable INTERFACE)
add_library(delta::portable ALIAS delta_portable)
target_include_directories(delta_portable INTERFACE ${PROJECT_SOURCE_DIR})
# errno is never read: square roots compile to one instruction, no NaN call-out (the IK hot path).
target_compile_options(delta_portable INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-fno-math-errno>)

add_library(delta_core STATIC)
add_library(delta::core ALIAS delta_core)
target_include_directories(delta_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(delta_core PUBLIC delta::portable Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
delta_target_defaults(delta_core)
target_compile_definitions(delta_core PUBLIC
  DELTA_RESOURCE_DIR="${PROJECT_SOURCE_DIR}/resources")

foreach(sub base profile kinematics program analysis control calibration plant)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
