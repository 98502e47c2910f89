// The 3D workspace dock: the session's position reports move the robot, the G-code panel's program is the toolpath, the
// job streamer's progress colours it.
#include "ui/studio/docks.h"

#include "core/program/program.h"
#include "device/job_streamer.h"
#include "device/robot_session.h"
#include "ui/gcode/gcode_panel.h"
#include "ui/mainwindow/main_window.h"
#include "ui/view3d/view3d_panel.h"

#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

namespace delta::ui {

namespace {

// Source line of each step of the shown program, to turn the streamer's "lines done" into the
// number of steps done (a line can make several steps: an arc becomes chords).
struct StepLines {
    std::vector<std::uint32_t> lines; // non-decreasing: the parser emits steps in line order

    void set(const Program& program) {
        lines.clear();
        lines.reserve(program.steps.size());
        for (const Step& s : program.steps)
            lines.push_back(s.line);
    }
    // Steps whose source line the firmware has finished.
    qint64 stepsDone(quint64 linesDone) const {
        const auto it = std::upper_bound(lines.begin(), lines.end(), linesDone,
                                         [](quint64 done, std::uint32_t line) { return done < line; });
        return qint64(it - lines.begin());
    }
};

} // namespace

void addView3dDock(MainWindow& window) {
    const Services& services = window.services();
    auto* panel = new View3dPanel(services.profile, &window);
    panel->setObjectName(QStringLiteral("view3dPanel"));
    window.addPanel(QStringLiteral("view3dDock"), MainWindow::tr("3D view"), panel, Qt::RightDockWidgetArea);

    // Live robot state.
    // Counts from a robot that is not homed are not measured from home: they place nothing.
    const auto showPose = [panel, session = services.session] {
        const bool known = session->positionKnown();
        if (known)
            panel->setCounts(session->position().counts);
        panel->setPoseKnown(known);
    };
    QObject::connect(services.session, &device::RobotSession::positionChanged, panel, showPose);
    QObject::connect(services.session, &device::RobotSession::stateChanged, panel, showPose);
    showPose();

    // The loaded job's toolpath.
    auto steps = std::make_shared<StepLines>();
    GcodePanel* gcode = window.gcodePanel();
    QObject::connect(gcode, &GcodePanel::programChanged, panel, [panel, steps](const Program& program) {
        steps->set(program);
        panel->setProgram(program);
    });
    if (!gcode->text().isEmpty())
        gcode->validateProgram(); // a job loaded before the dock existed

    // Job progress: done / pending, the running step highlighted.
    device::JobStreamer* streamer = services.streamer;
    QObject::connect(streamer, &device::JobStreamer::started, panel,
                     [panel](const device::JobCheck&) { panel->setProgress(0); });
    QObject::connect(streamer, &device::JobStreamer::progressed, panel, [panel, steps](const device::JobProgress& p) {
        panel->setProgress(steps->stepsDone(p.linesDone));
    });
    QObject::connect(streamer, &device::JobStreamer::finished, panel,
                     [panel, steps](const device::JobProgress&) { panel->setProgress(qint64(steps->lines.size())); });
}

} // namespace delta::ui
