// The studio's docks beyond the window's own panels: each panel is created, docked with
// MainWindow::addPanel and wired to the session. One file per dock: ui/studio/<dock>_dock.cpp.
#pragma once

namespace delta::ui {

class MainWindow;

// The 3D workspace view: robot state from the session, the loaded job and its progress.
void addView3dDock(MainWindow& window);
// The drawn path: each job's trace judged against the job (report panel, overlay in the 3D view); after the 3D view.
void addTraceDock(MainWindow& window);
// PID tuning: on the connected robot or on the plant model offline.
void addPidDock(MainWindow& window);
// Accuracy (eq. 7.1) and geometry calibration.
void addCalibrationDock(MainWindow& window);
// The default arrangement of all docks (call after adding them, before MainWindow::restoreLayout).
void arrangeDocks(MainWindow& window);
// Every dock of the application, arranged: the 3D view, PID tuning, calibration, then arrangeDocks.
void addDefaultDocks(MainWindow& window);

} // namespace delta::ui
