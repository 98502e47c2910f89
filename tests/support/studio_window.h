// StudioWindow: the main window as deltastudio composes it (a RobotSession, its job streamer, the sketch model, the
// window over them, on the thesis profile), its connection panel set to the in-process simulated robot at 8x real
// time; the ui tests add docks, restore the layout and show it as each needs.
#pragma once

#include "device/job_streamer.h"
#include "device/robot_session.h"
#include "ui/mainwindow/main_window.h"
#include "ui/sketch/sketch_model.h"

#include <memory>

struct StudioWindow {
    // Closes what was open and composes a new window (not shown).
    void compose();
    // Closes the window, then what it stands on.
    void close();

    std::unique_ptr<delta::device::RobotSession> session;
    std::unique_ptr<delta::device::JobStreamer> streamer;
    std::unique_ptr<delta::ui::SketchModel> sketch;
    std::unique_ptr<delta::ui::MainWindow> window;
};
