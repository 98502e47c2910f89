// The docks added to the window by the application: each panel is created, docked with
// MainWindow::addPanel and wired to the session here (app/ composes; ui/ displays).
// One file per dock: app/studio/<dock>_dock.cpp.
#pragma once

namespace delta::ui {
class MainWindow;
}

namespace delta::studio {

// The 3D workspace view: robot state from the session, the loaded job and its progress.
void addView3dDock(ui::MainWindow& window);
// PID tuning: on the connected robot or on the plant model offline.
void addPidDock(ui::MainWindow& window);
// Accuracy (eq. 7.1) and geometry calibration.
void addCalibrationDock(ui::MainWindow& window);
// The default arrangement of all docks (call after adding them, before MainWindow::restoreLayout).
void arrangeDocks(ui::MainWindow& window);
// Every dock of the application, arranged: the 3D view, PID tuning, calibration, then arrangeDocks.
void addDefaultDocks(ui::MainWindow& window);

} // namespace delta::studio
