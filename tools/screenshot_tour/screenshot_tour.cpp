// ScreenshotTour: a scripted walk through the window for docs/images (tools/screenshots runs it
// under Xvfb).
#include "tools/screenshot_tour/screenshot_tour.h"

#include "device/job_streamer.h"
#include "device/port_discovery.h"
#include "device/robot_session.h"
#include "ui/calibration/calibration_panel.h"
#include "ui/connection/connection_panel.h"
#include "ui/gcode/gcode_panel.h"
#include "ui/jog/jog_panel.h"
#include "ui/mainwindow/main_window.h"
#include "ui/pid/pid_panel.h"
#include "ui/report/contour_report_panel.h"

#include <QDockWidget>
#include <QPushButton>
#include <QSpinBox>

#include <QAction>
#include <QApplication>
#include <QDateTime>
#include <QDir>
#include <QPixmap>
#include <QScreen>

#include <cstdio>

namespace delta::ui {

ScreenshotTour::ScreenshotTour(MainWindow* window, QString directory, QObject* parent)
    : QObject(parent), window_(window), directory_(std::move(directory)) {
    poll_.setInterval(50);
    connect(&poll_, &QTimer::timeout, this, &ScreenshotTour::poll);
    using State = device::RobotState;
    device::RobotSession* s = window_->services().session;
    const auto settle = [] { return true; };
    steps_ = {
        {QStringLiteral("connect"),
         [this] {
             window_->connectionPanel()->selectPort(device::kSimulatedPortId);
             window_->connectionPanel()->toggleConnection();
         },
         [s] { return s->state() == State::Idle; }, 20000},
        {QStringLiteral("home"), [this] { window_->jogPanel()->homeAction()->trigger(); },
         [s] { return s->state() == State::Idle && s->homed() == device::Homed::Yes; }, 60000},
        {QStringLiteral("position"), [s] { s->requestPosition(); },
         [s] { return s->positionKnown() && s->state() == State::Idle; }, 10000},
        // An accuracy run of the thesis' five targets in the calibration tab.
        {QStringLiteral("calibration run"),
         [this] {
             raiseDock(QStringLiteral("calibrationDock"));
             if (CalibrationPanel* c = calibration())
                 c->runButton()->click();
         },
         [this] { return calibration() && calibration()->report() && calibration()->report()->rows.size() >= 5; },
         180000},
        {QStringLiteral("calibration-run.png@calibrationDock"), {}, settle, 800},
        // Two step responses of column A on the robot, soft gains then the defaults, overlaid.
        {QStringLiteral("pid gains soft"),
         [this] {
             pidGains({4, 10, 0.1});
         },
         {},
         1500},
        {QStringLiteral("pid step 1"),
         [this] {
             if (PidPanel* p = pid())
                 p->stepButton()->click();
         },
         [this] { return pid() && pid()->runs().size() >= 1; }, 60000},
        {QStringLiteral("pid gains default"),
         [this] {
             pidGains({12, 60, 0.3});
         },
         {},
         1500},
        {QStringLiteral("pid step 2"),
         [this] {
             if (PidPanel* p = pid())
                 p->stepButton()->click();
         },
         [this] { return pid() && pid()->runs().size() >= 2; }, 60000},
        {QStringLiteral("pid-two-runs.png@pidDock"), {}, settle, 800},
        {QStringLiteral("console in front"), [this] { raiseDock(QStringLiteral("consoleDock")); }, {}, 300},
        // A step test leaves the robot not homed (the firmware forgets the column's reference).
        {QStringLiteral("home again"), [this] { window_->jogPanel()->homeAction()->trigger(); },
         [s] { return s->state() == State::Idle && s->homed() == device::Homed::Yes && s->positionKnown(); }, 60000},
        {QStringLiteral("jog down"),
         [this] {
             window_->jogPanel()->setStepMm(10);
             window_->jogPanel()->jogStart({0, 0, -1});
             window_->jogPanel()->jogEnd();
         },
         [s] { return s->state() == State::Idle; }, 20000},
        {QStringLiteral("generate"), [this] { window_->gcodePanel()->generateFromSketch(); }, settle, 1000},
        {QStringLiteral("connected-idle.png"), {}, settle, 500},
        // The job once to its end with the trace on (the Drawn path tab's box, on by default with
        // Cap:TRACE): the report of the robot's own trace and the measured path in the 3D view.
        {QStringLiteral("traced run"),
         [this] {
             raiseDock(QStringLiteral("traceDock"));
             window_->gcodePanel()->runJob();
         },
         [this, s] { return s->state() == State::Idle && report() && report()->plotPoints() > 0; }, 300000},
        {QStringLiteral("trace-report.png@traceDock"), {}, settle, 800},
        {QStringLiteral("3d view in front"), [this] { raiseDock(QStringLiteral("view3dDock")); }, {}, 600},
        {QStringLiteral("view3d-trace.png@view3dDock"), {}, settle, 300},
        {QStringLiteral("g-code in front"), [this] { raiseDock(QStringLiteral("gcodeDock")); }, {}, 300},
        {QStringLiteral("console in front again"), [this] { raiseDock(QStringLiteral("consoleDock")); }, {}, 300},
        {QStringLiteral("run"), [this] { window_->gcodePanel()->runJob(); },
         [this, s] {
             return s->state() == State::Running && window_->services().streamer->progress().fraction() > 0.2;
         },
         180000},
        // A fifth of the job's path taken: let the pen draw a little more.
        {QStringLiteral("draw"), {}, {}, 1500},
        {QStringLiteral("running-job.png"), {}, settle, 100},
        // On a laptop screen the 3D view is a tab behind the G-code: to the front for its shot.
        {QStringLiteral("3d view in front"), [this] { raiseDock(QStringLiteral("view3dDock")); }, {}, 600},
        {QStringLiteral("view3d-job.png@view3dDock"), {}, settle, 100},
        {QStringLiteral("g-code in front"), [this] { raiseDock(QStringLiteral("gcodeDock")); }, {}, 300},
        // Until the robot reports it draws stroke 1's first line (source line 8, pen on the bed).
        {QStringLiteral("drawing"),
         {},
         [this] { return window_->services().streamer->progress().executingLine >= 8; },
         120000},
        {QStringLiteral("draw a little"), {}, {}, 1200},
        // Pause mid-drawing: "Pausing…" at once (grabbed before the robot's held report can arrive:
        // the window is painted now, no event is taken in between), then "Paused" once it is held.
        {QStringLiteral("pause"),
         [this] {
             window_->gcodePanel()->pauseAction()->trigger();
             window_->repaint();
             save(QStringLiteral("pausing.png"), {});
         },
         [s] { return s->state() == State::Paused; }, 10000},
        {QStringLiteral("paused.png"), {}, settle, 800},
        {QStringLiteral("resume"), [this] { window_->gcodePanel()->resumeAction()->trigger(); },
         [s] { return s->state() == State::Running; }, 10000},
        {QStringLiteral("draw on"), {}, {}, 800},
        {QStringLiteral("estop"), [this] { window_->emergencyStopAction()->trigger(); },
         [s] { return s->state() == State::Alarm; }, 10000},
        {QStringLiteral("alarm.png"), {}, settle, 500},
    };
}

void ScreenshotTour::start() {
    QDir().mkpath(directory_);
    window_->raise(); // the window as a first start lays it out on this screen
    current_ = 0;
    stepStartMs_ = QDateTime::currentMSecsSinceEpoch();
    if (steps_[0].action)
        steps_[0].action();
    poll_.start();
}

void ScreenshotTour::poll() {
    Step& step = steps_[current_];
    const qint64 elapsed = QDateTime::currentMSecsSinceEpoch() - stepStartMs_;
    // "<file>.png" grabs the window, "<file>.png@<dock>" one dock of it.
    const QStringList shot = step.name.split(QLatin1Char('@'));
    const bool isShot = shot.front().endsWith(QLatin1String(".png"));
    if (isShot) {
        // Let the window paint the last state changes before the grab.
        if (elapsed < step.timeoutMs)
            return;
        save(shot.front(), shot.size() > 1 ? shot.back() : QString());
    } else if (!step.ready) {
        // A plain wait.
        if (elapsed < step.timeoutMs)
            return;
    } else if (!step.ready()) {
        if (elapsed < step.timeoutMs)
            return;
        std::fprintf(stderr, "screenshot tour: step '%s' timed out after %d ms\n", qPrintable(step.name),
                     step.timeoutMs);
        failed_ = true;
    }
    next();
}

void ScreenshotTour::next() {
    ++current_;
    if (current_ >= steps_.size() || failed_) {
        poll_.stop();
        emit done(!failed_);
        QApplication::exit(failed_ ? 1 : 0);
        return;
    }
    stepStartMs_ = QDateTime::currentMSecsSinceEpoch();
    if (steps_[current_].action)
        steps_[current_].action();
}

CalibrationPanel* ScreenshotTour::calibration() const {
    return window_->findChild<CalibrationPanel*>(QStringLiteral("calibrationPanel"));
}

void ScreenshotTour::raiseDock(const QString& name) {
    if (QDockWidget* d = window_->dock(name)) {
        d->show();
        d->raise();
    }
}

ContourReportPanel* ScreenshotTour::report() const {
    return window_->findChild<ContourReportPanel*>(QStringLiteral("contourReportPanel"));
}

PidPanel* ScreenshotTour::pid() const {
    return window_->findChild<PidPanel*>(QStringLiteral("pidPanel"));
}

void ScreenshotTour::pidGains(const delta::control::PidGains& gains) {
    PidPanel* p = pid();
    if (!p) {
        std::fprintf(stderr, "screenshot tour: no PID panel\n");
        failed_ = true;
        return;
    }
    raiseDock(QStringLiteral("pidDock")); // docked, as a first start shows it
    p->setColumn(0);
    p->stepSizeBox()->setValue(300);
    p->stepDurationBox()->setValue(1500);
    p->setEditedGains(gains);
    p->applyButton()->click();
}

void ScreenshotTour::save(const QString& file, const QString& dockName) {
    const QString path = QDir(directory_).filePath(file);
    // The screen grab includes native child windows (the VTK view); grab() is the fallback.
    QRect area(QPoint(0, 0), window_->size());
    if (!dockName.isEmpty()) {
        QDockWidget* d = window_->dock(dockName);
        if (!d) {
            std::fprintf(stderr, "screenshot tour: no dock %s\n", qPrintable(dockName));
            failed_ = true;
            return;
        }
        if (d->isFloating()) {
            // A floating dock of plain widgets (no native VTK child): render it directly (with no
            // window manager under Xvfb its window may lie partly off the screen).
            write(d->grab(), path);
            return;
        }
        area = QRect(d->mapTo(window_, QPoint(0, 0)), d->size());
    }
    QPixmap shot;
    if (QScreen* screen = window_->screen())
        shot = screen->grabWindow(window_->winId(), area.x(), area.y(), area.width(), area.height());
    if (shot.isNull() || shot.size().width() < 100)
        shot = window_->grab(area);
    write(shot, path);
}

void ScreenshotTour::write(const QPixmap& shot, const QString& path) {
    if (!shot.save(path))
        std::fprintf(stderr, "screenshot tour: cannot write %s\n", qPrintable(path));
    else
        std::printf("wrote %s (%dx%d)\n", qPrintable(path), shot.width(), shot.height());
}

} // namespace delta::ui
