# core/plant/: the physical plant of the simulated robot, its own plain C++ library (no Qt, no Eigen)
# so that firmware-side host programs (deltasim, firmware tests) link it without delta_core.
add_library(delta_plant STATIC plant.cpp plant_params.cpp)
add_library(delta::plant ALIAS delta_plant)
target_include_directories(delta_plant PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(delta_plant PUBLIC delta::portable)
target_compile_definitions(delta_plant PUBLIC DELTA_PLANT_RESOURCE_DIR="${PROJECT_SOURCE_DIR}/resources/plant")
set_target_properties(delta_plant PROPERTIES AUTOMOC OFF)
delta_target_defaults(delta_plant)
