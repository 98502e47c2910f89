// The application's PID and calibration docks in the window on the in-process simulated robot: the robot is the PID
// target while connected; an accuracy run of the thesis' five targets fills the measured positions from the plant's
// true geometry and shows the report.
#include "studio_window.h"

#include "ui/studio/docks.h"

#include "core/calibration/accuracy.h"
#include "device/job_streamer.h"
#include "device/robot_session.h"
#include "ui/calibration/calibration_panel.h"
#include "ui/connection/connection_panel.h"
#include "ui/mainwindow/main_window.h"
#include "ui/pid/pid_panel.h"
#include "ui/sketch/sketch_model.h"

#include <QChart>
#include <QDockWidget>
#include <QLabel>
#include <QPushButton>
#include <QSettings>
#include <QSignalSpy>
#include <QStandardPaths>
#include <QTableWidget>
#include <QTest>

using namespace delta;
using State = device::RobotState;

class TstStudioDocks : public QObject {
    Q_OBJECT

private:
    StudioWindow studio_;

private slots:
    void initTestCase() {
        QStandardPaths::setTestModeEnabled(true);
        QSettings().clear();
        studio_.compose();
        ui::addPidDock(*studio_.window);
        ui::addCalibrationDock(*studio_.window);
        studio_.window->resize(1400, 900);
        studio_.window->show();
    }

    void robotIsThePidTargetWhileConnected() {
        auto* pid = studio_.window->findChild<ui::PidPanel*>(QStringLiteral("pidPanel"));
        QVERIFY(pid);
        QVERIFY(pid->currentBackend());
        QVERIFY(pid->currentBackend()->name().contains(QStringLiteral("offline")));
        auto* calib = studio_.window->findChild<ui::CalibrationPanel*>(QStringLiteral("calibrationPanel"));
        QVERIFY(calib);
        QVERIFY(!calib->hasTrueGeometry());
        studio_.window->connectionPanel()->toggleConnection();
        QVERIFY(QTest::qWaitFor([this] { return studio_.session->state() == State::Idle; }, 20000));
        QCOMPARE(pid->currentBackend()->name(), QStringLiteral("robot"));
        QVERIFY(calib->hasTrueGeometry());
    }

    void accuracyRunOfTheThesisFiveShowsTheReport() {
        auto* calib = studio_.window->findChild<ui::CalibrationPanel*>(QStringLiteral("calibrationPanel"));
        QVERIFY(calib);
        QCOMPARE(calib->targets(), defaultAccuracyTargets());
        QVERIFY(calib->runButton()->isEnabled());
        QSignalSpy finished(calib, &ui::CalibrationPanel::runFinished);
        QTest::mouseClick(calib->runButton(), Qt::LeftButton);
        QVERIFY2(finished.wait(240000) || finished.count() == 1, qPrintable(calib->statusText()));
        QCOMPARE(calib->resultTable()->rowCount(), 5);
        // Every measured cell was filled from the plant.
        for (int r = 0; r < 5; ++r)
            for (int c = 9; c < 12; ++c)
                QVERIFY(calib->resultTable()->item(r, c) && !calib->resultTable()->item(r, c)->text().isEmpty());
        QVERIFY(calib->report());
        QCOMPARE(calib->report()->rows.size(), std::size_t(5));
        // The simulated robot is the nominal one: it reaches its targets within a fraction of a mm.
        qInfo("accuracy run of the thesis five on the simulated robot: RMS %.4f mm, mean square %.5f %.5f %.5f mm²",
              calib->report()->rmsMm, calib->report()->meanSquareMm2.x(), calib->report()->meanSquareMm2.y(),
              calib->report()->meanSquareMm2.z());
        QVERIFY2(calib->report()->rmsMm < 0.3, qPrintable(QString::number(calib->report()->rmsMm)));
        bool shown = false;
        for (const QLabel* l : calib->findChildren<QLabel*>())
            shown = shown ||
                    (l->isVisible() && l->text().startsWith(QStringLiteral("Mean square (eq. 7.2) over 5 points")));
        QVERIFY(shown);
        QVERIFY(calib->statusText().contains(QStringLiteral("true position")));
    }

    // What a script (the docs' screenshot tour) does for "two step runs with different gains on
    // column A": the PID dock's panel by object name, gains in its boxes, its Run step button.
    void twoStepRunsInThePidDock() {
        auto* pid = studio_.window->findChild<ui::PidPanel*>(QStringLiteral("pidPanel"));
        QVERIFY(pid);
        QCOMPARE(pid->currentBackend()->name(), QStringLiteral("robot"));
        if (QDockWidget* d = studio_.window->dock(QStringLiteral("pidDock"))) {
            d->show();
            d->raise();
        }
        pid->setColumn(0);
        const control::PidGains stiff{12, 60, 0.3}, soft{0.8, 4, 0.01};
        for (const control::PidGains& g : {stiff, soft}) {
            QVERIFY(QTest::qWaitFor([this] { return studio_.session->state() == State::Idle; }, 60000));
            QSignalSpy added(pid, &ui::PidPanel::runAdded);
            pid->setEditedGains(g);
            QTest::mouseClick(pid->stepButton(), Qt::LeftButton);
            QVERIFY(added.wait(60000));
        }
        QCOMPARE(pid->runsOfColumn(0).size(), std::size_t(2));
        QCOMPARE(pid->metricsTable()->rowCount(), 2);
        QCOMPARE(pid->responseChart()->series().size(), 4); // position and set point per run
        if (qEnvironmentVariableIsSet("DELTA_SCREENSHOT_DIR")) {
            const QString dir = qEnvironmentVariable("DELTA_SCREENSHOT_DIR");
            QVERIFY(studio_.window->grab().save(dir + QStringLiteral("/window-pid.png")));
            QVERIFY(pid->grab().save(dir + QStringLiteral("/pid-panel.png")));
        }
        // The firmware's gains back to its defaults.
        QVERIFY(QTest::qWaitFor([this] { return studio_.session->state() == State::Idle; }, 60000));
        pid->setEditedGains(stiff);
        pid->applyGains();
    }

    void offlineAgainAfterDisconnecting() {
        auto* pid = studio_.window->findChild<ui::PidPanel*>(QStringLiteral("pidPanel"));
        auto* calib = studio_.window->findChild<ui::CalibrationPanel*>(QStringLiteral("calibrationPanel"));
        studio_.window->connectionPanel()->toggleConnection();
        QVERIFY(QTest::qWaitFor([this] { return studio_.session->state() == State::Disconnected; }, 10000));
        QVERIFY(pid->currentBackend()->name().contains(QStringLiteral("offline")));
        QVERIFY(!calib->hasTrueGeometry());
    }
};

QTEST_MAIN(TstStudioDocks)
#include "tst_studio_docks.moc"
