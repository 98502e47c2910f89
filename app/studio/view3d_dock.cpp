// The 3D workspace dock: the session's position reports move the robot in the scene.
#include "app/studio/docks.h"

#include "device/robot_session.h"
#include "ui/mainwindow/main_window.h"
#include "ui/view3d/view3d_panel.h"

namespace delta::studio {

void addView3dDock(ui::MainWindow& window) {
    const ui::Services& services = window.services();
    auto* panel = new ui::View3dPanel(services.profile, &window);
    panel->setObjectName(QStringLiteral("view3dPanel"));
    window.addPanel(QStringLiteral("view3dDock"), ui::MainWindow::tr("3D view"), panel,
                    Qt::RightDockWidgetArea);
    QObject::connect(services.session, &device::RobotSession::positionChanged, panel,
                     [panel](const device::RobotPosition& p) { panel->setCounts(p.counts); });
}

} // namespace delta::studio
