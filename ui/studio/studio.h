// Studio: the DeltaStudio window composed (robot profile, session, job streamer, sketch model, the
// main window with every dock), as deltastudio and the screenshot tool start it.
#pragma once

#include "ui/mainwindow/main_window.h"

#include <QString>
#include <QStringList>

#include <memory>

class QApplication;

namespace delta::device {
class RobotSession;
class JobStreamer;
} // namespace delta::device

namespace delta::ui {

class SketchModel;

// Application name, version and icon, and the Qt and DeltaStudio translations of the locale.
void setUpStudioApplication(const QString& version);

class Studio {
public:
    // `profilePath` empty: the last used profile, else the installed default; a profile that does
    // not load is named in a message box and the built-in thesis prototype is used.
    // `simSpeed`: simulated seconds per second for the simulated robot.
    Studio(const QString& profilePath, double simSpeed);
    ~Studio();
    Studio(const Studio&) = delete;
    Studio& operator=(const Studio&) = delete;

    MainWindow& window() { return *window_; }
    device::RobotSession& session() { return *session_; }

    // Opens the first of `files` (G-code by its extension, else a sketch) or, with none, the
    // drawing example (so Home → Run works at once).
    void openAtStart(const QStringList& files);
    // Selects `port` if given, then connects (once the event loop runs) unless `noConnect`: with a
    // port given, on a first start, or when the last used port is the simulated robot.
    void connectAtStart(const QString& port, bool noConnect);

private:
    bool firstStart_ = false; // no port saved yet
    Services services_;
    std::unique_ptr<device::RobotSession> session_;
    std::unique_ptr<device::JobStreamer> streamer_;
    std::unique_ptr<SketchModel> sketch_;
    std::unique_ptr<MainWindow> window_;
};

} // namespace delta::ui
