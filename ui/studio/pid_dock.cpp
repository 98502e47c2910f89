// The PID tuning dock: step tests and autotune on the connected robot, or on the plant model offline.
#include "ui/studio/docks.h"

#include "device/pid_tuning.h"
#include "device/robot_pid_tuning.h"
#include "device/robot_session.h"
#include "ui/mainwindow/main_window.h"
#include "ui/pid/pid_panel.h"

namespace delta::ui {

void addPidDock(MainWindow& window) {
    device::RobotSession* session = window.services().session;
    auto* panel = new PidPanel(&window);
    panel->setObjectName(QStringLiteral("pidPanel"));
    auto* offline = new device::OfflinePidTuning(panel);
    offline->setObjectName(QStringLiteral("offlinePidTuning"));
    panel->addBackend(offline); // index 0: current while no robot is connected
    if (session) {
        auto* robot = new device::RobotPidTuning(session, panel);
        robot->setObjectName(QStringLiteral("robotPidTuning"));
        panel->addBackend(robot); // index 1
        // The robot is the target while it is connected; the plant model otherwise.
        QObject::connect(session, &device::RobotSession::connected, panel, [panel] { panel->setCurrentBackend(1); });
        QObject::connect(session, &device::RobotSession::disconnected, panel, [panel] { panel->setCurrentBackend(0); });
        if (session->state() != device::RobotState::Disconnected && session->state() != device::RobotState::Connecting)
            panel->setCurrentBackend(1);
    }
    window.addPanel(QStringLiteral("pidDock"), MainWindow::tr("PID tuning"), panel, Qt::BottomDockWidgetArea);
}

} // namespace delta::ui
