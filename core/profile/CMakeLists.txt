# core/profile: the robot profile value type, its validation and its JSON form.
target_sources(delta_core PRIVATE
  robot_profile_defaults.cpp
  robot_profile_validate.cpp
  robot_profile_json.cpp
  robot_profile_paths.cpp
  marlin_geometry.cpp)
# Relative path from the installed executables to the installed resources (see resources/CMakeLists.txt).
file(RELATIVE_PATH delta_bin_to_data ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/deltastudio)
target_compile_definitions(delta_core PRIVATE DELTA_BIN_TO_DATA_DIR="${delta_bin_to_data}")
