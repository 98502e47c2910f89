# ui/studio: the studio composed (application set-up, profile, session, window) and the docks it adds
# to the main window, with their default arrangement.
target_sources(delta_ui PRIVATE
  studio.h studio.cpp
  robot_profile_offer.h robot_profile_offer.cpp
  docks.h view3d_dock.cpp pid_dock.cpp calibration_dock.cpp trace_dock.cpp layout.cpp)
