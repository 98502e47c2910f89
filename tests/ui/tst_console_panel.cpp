// Console panel on the simulated robot: a typed command goes out and its reply comes back, filter,
// history, refusal shown.
#include "device/robot_session.h"
#include "device/sim_transport.h"
#include "ui/console/console_panel.h"

#include <QCheckBox>
#include <QLineEdit>
#include <QStandardPaths>
#include <QTest>

using namespace delta;

class TstConsolePanel : public QObject {
    Q_OBJECT

private:
    std::unique_ptr<device::RobotSession> session_;
    std::unique_ptr<ui::ConsolePanel> panel_;

    // Sent lines are shown as they went on the wire (line number and checksum around the command).
    bool showsSent(const QString& command) const {
        for (const QString& l : panel_->visibleLines())
            if (l.startsWith(QLatin1String("> ")) && l.contains(command))
                return true;
        return false;
    }
    bool shows(const QString& text) const {
        for (const QString& l : panel_->visibleLines())
            if (l.contains(text))
                return true;
        return false;
    }

private slots:
    void initTestCase() {
        QStandardPaths::setTestModeEnabled(true);
        session_ = std::make_unique<device::RobotSession>(RobotProfile::thesisPrototype());
        panel_ = std::make_unique<ui::ConsolePanel>(session_.get());
        panel_->show();
        device::SimTransport::Options options;
        options.speed = 4;
        QVERIFY(session_->connectTransport(std::make_unique<device::SimTransport>(options)).ok());
        QVERIFY(QTest::qWaitFor([this] { return session_->state() == device::RobotState::Idle; }, 20000));
    }

    void typedCommandIsSentAndAnswered() {
        QTest::keyClicks(panel_->commandEdit(), QStringLiteral("M119"));
        QTest::keyClick(panel_->commandEdit(), Qt::Key_Return);
        QVERIFY(panel_->commandEdit()->text().isEmpty());
        QVERIFY(QTest::qWaitFor([this] { return showsSent(QStringLiteral("M119")); }, 3000));
        QVERIFY(QTest::qWaitFor([this] { return shows(QStringLiteral("Reporting endstop status")); }, 5000));
    }

    void filterShowsOnlyMatchingLines() {
        QTest::keyClicks(panel_->filterEdit(), QStringLiteral("endstop"));
        const QStringList lines = panel_->visibleLines();
        QVERIFY(!lines.isEmpty());
        for (const QString& l : lines)
            QVERIFY2(l.contains(QLatin1String("endstop"), Qt::CaseInsensitive), qPrintable(l));
        panel_->filterEdit()->clear();
        QVERIFY(showsSent(QStringLiteral("M119")));
    }

    void historyRecallsEarlierCommands() {
        QTest::keyClicks(panel_->commandEdit(), QStringLiteral("M114"));
        QTest::keyClick(panel_->commandEdit(), Qt::Key_Return);
        QTest::keyClick(panel_->commandEdit(), Qt::Key_Up);
        QCOMPARE(panel_->commandEdit()->text(), QStringLiteral("M114"));
        QTest::keyClick(panel_->commandEdit(), Qt::Key_Up);
        QCOMPARE(panel_->commandEdit()->text(), QStringLiteral("M119"));
        QTest::keyClick(panel_->commandEdit(), Qt::Key_Down);
        QTest::keyClick(panel_->commandEdit(), Qt::Key_Down);
        QVERIFY(panel_->commandEdit()->text().isEmpty());
    }

    // With "hide" on, the routine lines (oks, position reports, the robot's periodic executing-line
    // reports) are hidden; the reports that are news (the held/stopped ones) are shown.
    void routineReportsAreHiddenNewsIsShown() {
        QVERIFY(device::isRoutineReport(QStringLiteral("ok")));
        QVERIFY(device::isRoutineReport(QStringLiteral("echo:busy: processing")));
        QVERIFY(!device::isRoutineReport(QStringLiteral("echo:busy: processing more")));
        QVERIFY(device::isRoutineReport(QStringLiteral("X:? Y:? Z:? Count A:0 B:0 C:0")));
        QVERIFY(device::isRoutineReport(QStringLiteral("echo:exec T7 J5 P209")));
        QVERIFY(!device::isRoutineReport(QStringLiteral("echo:exec T7 J5 P212 held")));
        QVERIFY(!device::isRoutineReport(QStringLiteral("echo:exec T7 J5 P212 stopped")));
        QVERIFY(!device::isRoutineReport(QStringLiteral("echo:hold")));
        // The panel hides what the session classes as routine, and shows it again with hide off.
        QCheckBox* hide = panel_->findChild<QCheckBox*>();
        QVERIFY(hide->isChecked());
        for (const QString& l : panel_->visibleLines())
            QVERIFY2(!(l.startsWith(QLatin1String("< ")) && device::isRoutineReport(l.mid(2))), qPrintable(l));
        hide->setChecked(false);
        bool sawOk = false;
        for (const QString& l : panel_->visibleLines())
            sawOk = sawOk || l.startsWith(QLatin1String("< ok"));
        QVERIFY2(sawOk, "the oks are shown with hide off");
        hide->setChecked(true);
    }

    void firmwareRefusalIsShown() {
        // Motion before homing is refused by the firmware (or by the session) with the reason.
        QTest::keyClicks(panel_->commandEdit(), QStringLiteral("G1 X10 Y0 Z100 F600"));
        QTest::keyClick(panel_->commandEdit(), Qt::Key_Return);
        QVERIFY(
            QTest::qWaitFor([this] { return shows(QStringLiteral("home")) || shows(QStringLiteral("G28")); }, 5000));
    }
};

QTEST_MAIN(TstConsolePanel)
#include "tst_console_panel.moc"
