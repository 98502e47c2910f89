// The accuracy and calibration dock; on the in-process simulated robot the plant's true geometry fills the measured
// positions.
#include "ui/studio/docks.h"

#include "core/calibration/true_geometry.h"
#include "device/robot_session.h"
#include "ui/calibration/calibration_panel.h"
#include "ui/mainwindow/main_window.h"
#ifdef DELTA_HAVE_SIM_ROBOT
#include "device/sim_transport.h"
#endif

namespace delta::ui {

namespace {
// The truth the panel may read: the simulated plant's geometry when the session runs over the
// in-process robot; nothing on a real robot or a deltasim pty (the user types the measurements,
// or loads deltasim's --dump-params with deltactl accuracy --true-geometry).
std::optional<RobotProfile> trueGeometry(device::RobotSession* session, const RobotProfile& nominal) {
#ifdef DELTA_HAVE_SIM_ROBOT
    if (auto* sim = qobject_cast<device::SimTransport*>(session->transport()); sim && sim->robot())
        return profileWithTrueGeometry(nominal, sim->robot()->plant().params());
#else
    Q_UNUSED(session);
    Q_UNUSED(nominal);
#endif
    return std::nullopt;
}
} // namespace

void addCalibrationDock(MainWindow& window) {
    const Services& services = window.services();
    auto* panel = new CalibrationPanel(services.session, services.profile, services.profilePath, &window);
    panel->setObjectName(QStringLiteral("calibrationPanel"));
    window.addPanel(QStringLiteral("calibrationDock"), MainWindow::tr("Calibration"), panel, Qt::BottomDockWidgetArea);
    if (device::RobotSession* session = services.session) {
        const RobotProfile nominal = services.profile;
        QObject::connect(session, &device::RobotSession::connected, panel,
                         [panel, session, nominal] { panel->setTrueGeometry(trueGeometry(session, nominal)); });
        QObject::connect(session, &device::RobotSession::disconnected, panel,
                         [panel] { panel->setTrueGeometry(std::nullopt); });
        if (session->state() != device::RobotState::Disconnected)
            panel->setTrueGeometry(trueGeometry(session, nominal));
    }
}

} // namespace delta::ui
