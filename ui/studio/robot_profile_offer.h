// RobotProfileOffer: when the connected robot reports a geometry of its own (a Marlin delta's M665/M666/M92, read by
// device/robot_geometry.h) that differs from the loaded profile, a bar above the window offers to use it. Non-modal:
// the window works on while it is shown; it says what the robot reported and what "Use it" changes.
#pragma once

#include "core/profile/robot_profile.h"

#include <QObject>
#include <QString>

#include <optional>

class QAction;
class QLabel;
class QMainWindow;
class QToolBar;

namespace delta::device {
class RobotSession;
}

namespace delta::ui {

class RobotProfileOffer : public QObject {
    Q_OBJECT
public:
    // `profilePath`: where "Use it" saves the robot's profile.
    RobotProfileOffer(device::RobotSession* session, QMainWindow* window, QString profilePath);

    bool offered() const; // the bar is shown
    QString text() const; // what it says
    // "Use it": the session checks moves, jogs and jobs against the robot's profile, saved to profilePath.
    void use();

signals:
    void used(const QString& message); // for the status bar

private:
    void onSettings(const QStringList& m503Lines);
    void dismiss();

    device::RobotSession* session_;
    QString profilePath_;
    std::optional<RobotProfile> robot_;
    QToolBar* bar_ = nullptr;
    QLabel* label_ = nullptr;
};

} // namespace delta::ui
