# ui/sketch: the sketch canvas, its model with undo, and the sketch panel around it.
target_sources(delta_ui PRIVATE
  sketch_model.h sketch_model.cpp
  sketch_canvas.h sketch_canvas.cpp
  sketch_panel.h sketch_panel.cpp
  sketch_document.h sketch_document.cpp)
