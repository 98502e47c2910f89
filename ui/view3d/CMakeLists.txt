# ui/view3d: the VTK 3D workspace view (Qt 6 ↔ VTK bridge widget, the scene and its parts, the dock panel).
target_sources(delta_ui PRIVATE
  vtk_widget.h vtk_widget.cpp
  workspace_scene.h workspace_scene.cpp
  scene_actors.h scene_actors.cpp
  robot_actors.h robot_actors.cpp
  workspace_layers.h workspace_layers.cpp
  toolpath_lod.h toolpath_lod.cpp
  toolpath_actor.h toolpath_actor.cpp
  trace_actor.h trace_actor.cpp
  view3d_panel.h view3d_panel.cpp
)
