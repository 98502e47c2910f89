# ui/gcode: the G-code panel (editor, highlighting, validation list, job controls).
target_sources(delta_ui PRIVATE
  gcode_editor.h gcode_editor.cpp
  gcode_highlighter.h gcode_highlighter.cpp
  gcode_panel.h gcode_panel.cpp)
