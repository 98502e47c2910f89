# ui/connection: port, baud, connect/disconnect, firmware info, clear errors.
target_sources(delta_ui PRIVATE connection_panel.h connection_panel.cpp)
