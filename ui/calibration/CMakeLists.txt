# ui/calibration: accuracy test (thesis §7.1) and geometry calibration panel.
target_sources(delta_ui PRIVATE calibration_panel.h calibration_panel.cpp)
