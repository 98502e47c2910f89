# ui/view3d: the VTK 3D workspace view (Qt 6 ↔ VTK bridge widget, the scene, the dock panel).
target_sources(delta_ui PRIVATE
  vtk_widget.h vtk_widget.cpp
  workspace_scene.h workspace_scene.cpp
  view3d_panel.h view3d_panel.cpp
)
