# ui/common: small widgets shared by the panels.
target_sources(delta_ui PRIVATE lamp.h lamp.cpp)
