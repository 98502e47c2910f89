# ui/common: small widgets and helpers shared by the panels.
target_sources(delta_ui PRIVATE lamp.h lamp.cpp message_label.h message_label.cpp save_file_dialog.h
               save_file_dialog.cpp)
