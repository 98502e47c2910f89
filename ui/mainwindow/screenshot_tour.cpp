// ScreenshotTour: a scripted walk through the window for docs/images (tools/screenshots runs it
// under Xvfb).
#include "ui/mainwindow/screenshot_tour.h"

#include "device/job_streamer.h"
#include "device/port_discovery.h"
#include "device/robot_session.h"
#include "ui/connection/connection_panel.h"
#include "ui/gcode/gcode_panel.h"
#include "ui/jog/jog_panel.h"
#include "ui/mainwindow/main_window.h"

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
         [s] { return s->state() == State::Idle && s->homed() == 1; }, 60000},
        {QStringLiteral("position"), [s] { s->requestPosition(); },
         [s] { return s->positionKnown() && s->state() == State::Idle; }, 10000},
        {QStringLiteral("jog down"),
         [this] {
             window_->jogPanel()->setStepMm(10);
             window_->jogPanel()->jogStart({0, 0, -1});
             window_->jogPanel()->jogEnd();
         },
         [s] { return s->state() == State::Idle; }, 20000},
        {QStringLiteral("generate"), [this] { window_->gcodePanel()->generateFromSketch(); },
         settle, 1000},
        {QStringLiteral("connected-idle.png"), {}, settle, 500},
        {QStringLiteral("run"), [this] { window_->gcodePanel()->runJob(); },
         [s] { return s->state() == State::Running && s->position().zMm < 2; }, 180000},
        // Pen down on the paper: let it draw a little.
        {QStringLiteral("draw"), {}, {}, 2500},
        {QStringLiteral("running-job.png"), {}, settle, 100},
        {QStringLiteral("estop"), [this] { window_->emergencyStopAction()->trigger(); },
         [s] { return s->state() == State::Alarm; }, 10000},
        {QStringLiteral("alarm.png"), {}, settle, 500},
    };
}

void ScreenshotTour::start() {
    QDir().mkpath(directory_);
    window_->resize(1440, 900);
    window_->raise();
    current_ = 0;
    stepStartMs_ = QDateTime::currentMSecsSinceEpoch();
    if (steps_[0].action)
        steps_[0].action();
    poll_.start();
}

void ScreenshotTour::poll() {
    Step& step = steps_[current_];
    const qint64 elapsed = QDateTime::currentMSecsSinceEpoch() - stepStartMs_;
    const bool isShot = step.name.endsWith(QLatin1String(".png"));
    if (isShot) {
        // Let the window paint the last state changes before the grab.
        if (elapsed < step.timeoutMs)
            return;
        save(step.name);
    } else if (!step.ready) {
        // A plain wait.
        if (elapsed < step.timeoutMs)
            return;
    } else if (!step.ready()) {
        if (elapsed < step.timeoutMs)
            return;
        std::fprintf(stderr, "screenshot tour: step '%s' timed out after %d ms\n",
                     qPrintable(step.name), step.timeoutMs);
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

void ScreenshotTour::save(const QString& file) {
    const QString path = QDir(directory_).filePath(file);
    // The screen grab includes native child windows (the VTK view); grab() is the fallback.
    QPixmap shot;
    if (QScreen* screen = window_->screen())
        shot = screen->grabWindow(window_->winId());
    if (shot.isNull() || shot.size().width() < 100)
        shot = window_->grab();
    if (!shot.save(path))
        std::fprintf(stderr, "screenshot tour: cannot write %s\n", qPrintable(path));
    else
        std::printf("wrote %s (%dx%d)\n", qPrintable(path), shot.width(), shot.height());
}

} // namespace delta::ui
