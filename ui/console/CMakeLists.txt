# ui/console: sent/received lines with a filter and a command entry.
target_sources(delta_ui PRIVATE console_panel.h console_panel.cpp)
