# ui/jog: home, XYZ and runner jog, feed, gripper, live position and limit switch lamps.
target_sources(delta_ui PRIVATE jog_panel.h jog_panel.cpp)
