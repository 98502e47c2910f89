// The whole window on the simulated robot: a sketch drawn with the mouse becomes a job that
// validates and runs to completion; the emergency stop halts a running job; settings and shortcuts.
#include "studio_window.h"

#include "device/job_streamer.h"
#include "device/port_discovery.h"
#include "device/robot_session.h"
#include "ui/connection/connection_panel.h"
#include "ui/gcode/gcode_editor.h"
#include "ui/gcode/gcode_panel.h"
#include "ui/jog/jog_panel.h"
#include "ui/mainwindow/main_window.h"
#include "ui/sketch/sketch_document.h"
#include "ui/sketch/sketch_panel.h"

#include <QAction>
#include <QApplication>
#include <QDockWidget>
#include <QLabel>
#include <QListWidget>
#include <QMenuBar>
#include <QProgressBar>
#include <QSettings>
#include <QSignalSpy>
#include <QStandardPaths>
#include <QStatusBar>
#include <QTest>

using namespace delta;
using State = device::RobotState;

class TstMainWindow : public QObject {
    Q_OBJECT

private:
    StudioWindow studio_;

    bool waitIdle(int timeoutMs = 30000) {
        return QTest::qWaitFor([this] { return studio_.session->state() == State::Idle; }, timeoutMs);
    }
    Eigen::Vector3d pos() const {
        const device::RobotPosition& p = studio_.session->position();
        return {p.xMm, p.yMm, p.zMm};
    }
    void connectAndHome() {
        if (studio_.session->state() == State::Alarm)
            QVERIFY(studio_.session->clearAlarm().ok());
        if (studio_.session->state() == State::Disconnected)
            studio_.window->connectionPanel()->toggleConnection();
        QVERIFY(QTest::qWaitFor([this] { return studio_.session->state() == State::Idle; }, 20000));
        studio_.window->jogPanel()->homeAction()->trigger();
        QVERIFY(QTest::qWaitFor(
            [this] {
                return studio_.session->homed() == device::Homed::Yes && studio_.session->state() == State::Idle;
            },
            60000));
    }
    void drag(ui::SketchCanvas* c, QPointF a, QPointF b) {
        QTest::mousePress(c->viewport(), Qt::LeftButton, {}, c->toView(a));
        for (int i = 1; i <= 6; ++i)
            QTest::mouseMove(c->viewport(), c->toView(a + (b - a) * i / 6.0));
        QTest::mouseRelease(c->viewport(), Qt::LeftButton, {}, c->toView(b));
    }

private slots:
    void initTestCase() {
        QStandardPaths::setTestModeEnabled(true);
        QSettings().clear();
        studio_.compose();
        studio_.window->restoreLayout();
        studio_.window->show();
        studio_.window->activateWindow();
        QVERIFY(QTest::qWaitForWindowActive(studio_.window.get()));
        QCOMPARE(studio_.window->connectionPanel()->selectedPort(), device::kSimulatedPortId);
    }

    void shortcutsAreShownInTheMenus() {
        QAction* estop = studio_.window->emergencyStopAction();
        QVERIFY(estop->shortcuts().contains(QKeySequence(Qt::Key_Escape)));
        QCOMPARE(estop->shortcutContext(), Qt::ApplicationShortcut);
        int withShortcut = 0;
        for (QAction* menu : studio_.window->menuBar()->actions())
            for (QAction* a : menu->menu()->actions())
                if (!a->shortcut().isEmpty())
                    ++withShortcut;
        QVERIFY(withShortcut >= 15);
        QVERIFY(studio_.window->dock(QStringLiteral("jogDock")));
        QVERIFY(studio_.window->dock(QStringLiteral("consoleDock")));
    }

    void drawnSketchGeneratesAValidJobThatRunsToCompletion() {
        connectAndHome();
        ui::SketchPanel* sp = studio_.window->sketchPanel();
        ui::SketchCanvas* canvas = sp->canvas();
        canvas->centerOn(0, 0);
        sp->toolAction(ui::SketchCanvas::Tool::Rectangle)->trigger();
        drag(canvas, {-30, -20}, {30, 20});
        sp->toolAction(ui::SketchCanvas::Tool::Line)->trigger();
        drag(canvas, {-30, -20}, {30, 20});
        QCOMPARE(studio_.sketch->shapes().size(), 2);
        QVERIFY(canvas->outsideIds().isEmpty());

        ui::GcodePanel* gp = studio_.window->gcodePanel();
        gp->generateAction()->trigger();
        QVERIFY2(gp->errorList()->count() == 0,
                 qPrintable(gp->errorList()->count() ? gp->errorList()->item(0)->text() : QString()));
        QVERIFY(gp->text().contains(QLatin1String("G1")));
        QSignalSpy finished(studio_.streamer.get(), &device::JobStreamer::finished);
        QSignalSpy progressed(studio_.streamer.get(), &device::JobStreamer::progressed);
        gp->runAction()->trigger();
        QVERIFY(QTest::qWaitFor([&] { return finished.count() > 0; }, 240000));
        QCOMPARE(studio_.streamer->state(), device::JobStreamer::State::Done);
        QVERIFY(progressed.count() > 5);
        QCOMPARE(gp->progressBar()->value(), gp->progressBar()->maximum());
        // The pen ends up: at the pen-up height over the last point. The position is telemetry
        // (auto reports): the last report may still be on its way when the job finishes.
        QTRY_VERIFY2_WITH_TIMEOUT(std::abs(pos().z() - studio_.sketch->heights().penUpZMm) < 0.5,
                                  qPrintable(QStringLiteral("z %1 mm").arg(pos().z())), 5000);
    }

    void invalidGcodeListsClickableErrors() {
        ui::GcodePanel* gp = studio_.window->gcodePanel();
        gp->setText(QStringLiteral("G90\nG1 X0 Y0 Z100 F600\nG1 X400 Y0 Z100\nG1 X0 Y0 Z100\n"));
        QVERIFY(!gp->validateProgram());
        QVERIFY(gp->errorList()->count() >= 1);
        QListWidgetItem* item = gp->errorList()->item(0);
        QCOMPARE(item->data(Qt::UserRole).toInt(), 3);
        QTest::mouseClick(gp->errorList()->viewport(), Qt::LeftButton, {},
                          gp->errorList()->visualItemRect(item).center());
        QCOMPARE(gp->editor()->textCursor().blockNumber(), 2);
        QVERIFY(!gp->runJob());
    }

    void emergencyStopHaltsARunningJob() {
        connectAndHome();
        ui::GcodePanel* gp = studio_.window->gcodePanel();
        // A long job: back and forth 20 times over 100 mm.
        QString job = QStringLiteral("G90\nG0 X-50 Y0 Z120 F3000\n");
        for (int i = 0; i < 20; ++i)
            job += QStringLiteral("G1 X50 Y0 Z120 F1800\nG1 X-50 Y0 Z120\n");
        gp->setText(job);
        QVERIFY(gp->runJob());
        QVERIFY(QTest::qWaitFor([this] { return studio_.streamer->progress().fraction() > 0.05; }, 30000));
        QCOMPARE(studio_.session->state(), State::Running);
        // Esc wherever the focus is (here: the G-code editor).
        gp->editor()->setFocus();
        QTest::keyClick(QApplication::focusWidget(), Qt::Key_Escape);
        QVERIFY(QTest::qWaitFor([this] { return studio_.session->state() == State::Alarm; }, 3000));
        QVERIFY(studio_.streamer->state() != device::JobStreamer::State::Streaming);
        // Nothing more is fed or confirmed, and the robot stays in the alarm (motors off: with
        // gravity the effector may still settle, so the position is not what is compared).
        const quint64 done = studio_.streamer->progress().commandsDone;
        QTest::qWait(1000);
        QCOMPARE(studio_.streamer->progress().commandsDone, done);
        QCOMPARE(studio_.session->state(), State::Alarm);
        QVERIFY(studio_.streamer->progress().fraction() < 0.9);
        QVERIFY(
            studio_.window->findChild<QLabel*>(QStringLiteral("statusAlarm"))->text().contains(QLatin1String("ALARM")));
        // The job's label names where the robot stopped and counts no time left.
        const QLabel* eta = studio_.window->findChild<QLabel*>(QStringLiteral("jobEta"));
        QVERIFY(eta);
        QVERIFY2(QTest::qWaitFor([eta] { return eta->text().startsWith(QLatin1String("stopped in line ")); }, 5000),
                 qPrintable(eta->text()));
        QVERIFY2(!eta->text().contains(QLatin1String("left")), qPrintable(eta->text()));
    }

    // Validate (F6) answers a good job too, in the panel and in the status bar, with the robot
    // time planned with the limits the firmware reported (unknown while none are known).
    void validateAnswersOnSuccess() {
        ui::GcodePanel* gp = studio_.window->gcodePanel();
        gp->setText(QStringLiteral("G90\nG1 X0 Y0 Z100 F600\nG1 X20 Y0 Z100\nG1 X20 Y20 Z100\n"));
        if (studio_.session->state() == State::Disconnected) {
            QVERIFY(gp->validateProgram());
            const QString unknown = studio_.window->statusBar()->currentMessage();
            QVERIFY2(unknown.startsWith(QLatin1String("No problems: 3 moves,")) &&
                         unknown.contains(QLatin1String(" mm, time unknown: not connected")),
                     qPrintable(unknown));
        }
        connectAndHome();
        QVERIFY(QTest::qWaitFor([this] { return studio_.session->machineMotion().has_value(); }, 10000));
        QVERIFY(gp->validateProgram());
        QCOMPARE(gp->errorList()->count(), 0);
        const QString said = studio_.window->statusBar()->currentMessage();
        QVERIFY2(said.startsWith(QLatin1String("No problems: 3 moves,")) && said.contains(QLatin1String(" mm, about ")),
                 qPrintable(said));
        // The same figure as the streamer's check: JobTime over the same lines and limits.
        device::JobModel model;
        model.motion = studio_.session->machineMotion();
        auto source = device::JobSource::fromText(gp->text().toUtf8(), QStringLiteral("job"));
        const device::RobotPosition& p = studio_.session->position();
        const device::JobCheck check =
            device::validateJob(*source, studio_.session->profile(), Eigen::Vector3d(p.xMm, p.yMm, p.zMm), model);
        QVERIFY(check.estimateKnown && check.estimatedS > 10);
        QVERIFY2(said.endsWith(device::jobTimeText(check)), qPrintable(said + " / " + device::jobTimeText(check)));
    }

    // The first start: the example sketch is loaded and the editor is empty; Home then Run runs
    // the sketch's job and says the G-code was generated.
    void runWithAnEmptyEditorRunsTheLoadedSketch() {
        QVERIFY(studio_.window->openSketchFile(ui::exampleSketchPath(), true));
        QVERIFY(!studio_.sketch->shapes().empty());
        connectAndHome();
        ui::GcodePanel* gp = studio_.window->gcodePanel();
        gp->setText(QString());
        QSignalSpy started(studio_.streamer.get(), &device::JobStreamer::started);
        QVERIFY(gp->runJob());
        QVERIFY(gp->text().contains(QLatin1String("G1")));
        QVERIFY2(studio_.window->statusBar()->currentMessage().contains(
                     QLatin1String("generated the G-code from the sketch")),
                 qPrintable(studio_.window->statusBar()->currentMessage()));
        QVERIFY(started.count() == 1 || started.wait(10000));
        QVERIFY(QTest::qWaitFor([this] { return studio_.streamer->progress().commandsDone > 3; }, 30000));
        gp->abortAction()->trigger();
        QVERIFY(QTest::qWaitFor([this] { return studio_.streamer->state() != device::JobStreamer::State::Streaming; },
                                10000));
    }

    void layoutAndPortAreSavedInSettings() {
        studio_.window->close();
        QSettings settings;
        QCOMPARE(settings.value(QStringLiteral("robot/port")).toString(), device::kSimulatedPortId);
        QVERIFY(!settings.value(QStringLiteral("window/state")).toByteArray().isEmpty());
        QVERIFY(QStandardPaths::isTestModeEnabled());
    }
};

QTEST_MAIN(TstMainWindow)
#include "tst_main_window.moc"
