// The drawn-path dock: each job traced (device/trace_recorder, when the firmware has Cap:TRACE and the panel's
// checkbox is on), then judged against the job (core/analysis/trace_report): the report in its panel, the measured
// path over the toolpath in the 3D view, a click on a place selecting its line in the G-code editor.
#include "ui/studio/docks.h"

#include "core/analysis/trace_report.h"
#include "device/job_streamer.h"
#include "device/robot_session.h"
#include "device/trace_recorder.h"
#include "ui/gcode/gcode_editor.h"
#include "ui/gcode/gcode_panel.h"
#include "ui/mainwindow/main_window.h"
#include "ui/report/contour_report_panel.h"
#include "ui/view3d/trace_actor.h"
#include "ui/view3d/view3d_panel.h"

#include <memory>

namespace delta::ui {

namespace {

constexpr int kTraceHz = 100;
constexpr double kErrorScaleMm = 0.1; // drawn red from here on: issue 18's target for the largest error

// What one job's trace needs beyond the recorder: the job's text as it ran.
struct TracedJob {
    QString gcode;
};

void showJudgement(MainWindow& window, ContourReportPanel* panel, const device::TraceRecorder& recorder,
                   const QString& gcode) {
    const TraceJudgement j = judgeTrace(gcode.toStdString(), "job", window.services().profile, recorder.rows());
    View3dPanel* view = window.findChild<View3dPanel*>(QStringLiteral("view3dPanel"));
    if (!j.ok()) {
        panel->setMessage(ContourReportPanel::tr("No report for this job: %1 (%2)")
                              .arg(QString::fromStdString(j.error.toString()), recorder.summary()));
        if (view) {
            view->trace().clear();
            view->traceChanged();
        }
        return;
    }
    panel->setReport(*j.report, j.samples, gcode.split(QLatin1Char('\n')), recorder.summary());
    if (view) {
        std::vector<std::optional<Eigen::Vector3d>> points;
        points.reserve(recorder.rows().size());
        for (const TraceRow& r : recorder.rows())
            points.push_back(r.posMm);
        view->trace().setTrace(points, j.rowErrorMm, kErrorScaleMm);
        view->traceChanged();
    }
}

} // namespace

void addTraceDock(MainWindow& window) {
    const Services& services = window.services();
    auto* panel = new ContourReportPanel(&window);
    panel->setObjectName(QStringLiteral("contourReportPanel"));
    window.addPanel(QStringLiteral("traceDock"), MainWindow::tr("Drawn path"), panel, Qt::BottomDockWidgetArea);
    device::RobotSession* session = services.session;
    auto* recorder = new device::TraceRecorder(session, panel);
    auto job = std::make_shared<TracedJob>();

    const auto available = [panel, session] {
        const bool has = session->state() != device::RobotState::Disconnected &&
                         device::TraceRecorder::supported(session->firmware());
        panel->setTraceAvailable(has, ContourReportPanel::tr("The firmware has no trace (Cap:TRACE)"));
    };
    QObject::connect(session, &device::RobotSession::connected, panel, available);
    QObject::connect(session, &device::RobotSession::disconnected, panel, available);
    available();

    // A job starts (the session turns Running before the streamer sends the job's first line, so the trace's
    // start goes ahead of the job's own commands and its line count).
    QObject::connect(session, &device::RobotSession::stateChanged, panel,
                     [session, panel, recorder, job, &window](device::RobotState s) {
                         if (s != device::RobotState::Running || recorder->running() || !panel->traceWanted())
                             return;
                         job->gcode = window.gcodePanel()->text();
                         if (const device::Result r = recorder->start(
                                 device::TraceRecorder::defaultHz(session->firmware(), kTraceHz),
                                 [panel](const QString& e) {
                                     if (!e.isEmpty())
                                         panel->setMessage(
                                             ContourReportPanel::tr("The trace did not start: %1").arg(e));
                                 });
                             !r)
                             panel->setMessage(r.message());
                         else
                             panel->setMessage(ContourReportPanel::tr("Recording the drawn path…"));
                     });
    // The job ended (however): stop the trace, then judge it.
    const auto ended = [panel, recorder, job, &window] {
        if (!recorder->running())
            return;
        const device::Result r = recorder->stop([panel, recorder, job, &window](const QString& e) {
            if (!e.isEmpty())
                panel->setMessage(ContourReportPanel::tr("The trace did not stop: %1").arg(e));
            else
                showJudgement(window, panel, *recorder, job->gcode);
        });
        if (!r) // the link is down: judge what came
            showJudgement(window, panel, *recorder, job->gcode);
    };
    device::JobStreamer* streamer = services.streamer;
    QObject::connect(streamer, &device::JobStreamer::finished, panel, ended);
    QObject::connect(streamer, &device::JobStreamer::failed, panel, ended);
    QObject::connect(streamer, &device::JobStreamer::aborted, panel, ended);

    QObject::connect(panel, &ContourReportPanel::lineActivated, &window, [&window](int line) {
        window.gcodePanel()->editor()->goToLine(line);
        window.gcodePanel()->editor()->setFocus();
    });
}

} // namespace delta::ui
