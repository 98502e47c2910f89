# ui/mainwindow: the main window (docks, menus, tool bar, status bar) and the screenshot tour.
target_sources(delta_ui PRIVATE
  main_window.h main_window.cpp
  screenshot_tour.h screenshot_tour.cpp)
