# ui/mainwindow: the main window (docks, menus, tool bar, status bar).
target_sources(delta_ui PRIVATE
  main_window.h main_window.cpp)
