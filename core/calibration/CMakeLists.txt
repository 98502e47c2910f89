target_sources(delta_core PRIVATE accuracy.cpp calibration.cpp measurement_plan.cpp true_geometry.cpp)
