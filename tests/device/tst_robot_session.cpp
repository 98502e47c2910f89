// Tests of RobotSession against the in-process simulated robot: the state machine, refusals with reasons (state,
// workspace, homing), jogs with cancel, reports parsed into structs.
#include "core/portable/crc16.h"
#include "device/robot_session.h"
#include "device/sim_transport.h"
#include "sim_session.h"

#include <QSignalSpy>
#include <QTest>

#include <optional>

using namespace delta;
using namespace delta::device;

namespace {
// A device that answers "ok" to every line and never names itself: what an unknown G-code
// speaker looks like to the handshake.
class OkToEverything : public Transport {
public:
    explicit OkToEverything(QByteArray name = {}) : name_(std::move(name)) {}
    Result open() override {
        open_ = true;
        return Result::success();
    }
    void close() override { open_ = false; }
    bool isOpen() const override { return open_; }
    QString description() const override { return QStringLiteral("ok-to-everything"); }
    void write(const QByteArray& bytes) override {
        line_ += bytes;
        for (int e = line_.indexOf('\n'); e >= 0; e = line_.indexOf('\n')) {
            const bool m115 = line_.left(e).contains("M115");
            line_.remove(0, e + 1);
            const QByteArray reply =
                (m115 && !name_.isEmpty() ? "FIRMWARE_NAME:" + name_ + "\n" : QByteArray()) + "ok\n";
            QMetaObject::invokeMethod(
                this, [this, reply] { emit dataReceived(reply); }, Qt::QueuedConnection);
        }
    }

private:
    QByteArray name_, line_;
    bool open_ = false;
};

bool connectSim(RobotSession& s) {
    SimTransport::Options o;
    o.config.instantMotion = true;
    return connectInProcess(s, o);
}

bool waitIdle(RobotSession& s, int ms = 20000) {
    return QTest::qWaitFor([&] { return s.settled(); }, ms);
}
} // namespace

class TstRobotSession : public QObject {
    Q_OBJECT
private slots:
    void refusesWhenDisconnected() {
        RobotSession s(RobotProfile::thesisPrototype());
        const Result r = s.home();
        QVERIFY(!r);
        QCOMPARE(r.message(), QStringLiteral("cannot home: not connected"));
        QVERIFY(!s.moveTo(0, 0, 100, 10));
        QVERIFY(!s.emergencyStop());
    }

    void openErrorNamesTheCause() {
        RobotSession s(RobotProfile::thesisPrototype());
        const Result r = s.connectTo(QStringLiteral("/dev/does-not-exist-ttyUSB9"));
        QVERIFY(!r);
        QVERIFY2(r.message().contains(QLatin1String("no such device")), qPrintable(r.message()));
        QCOMPARE(s.state(), RobotState::Disconnected);
    }

    void connectsAndReportsPosition() {
        RobotSession s(RobotProfile::thesisPrototype());
        QSignalSpy states(&s, &RobotSession::stateChanged);
        QVERIFY(connectSim(s));
        QCOMPARE(s.state(), RobotState::Idle);
        QCOMPARE(states.at(0).at(0).value<RobotState>(), RobotState::Connecting);
        QVERIFY(s.firmware().isDeltaStudio());
        // Not homed yet: the counts are real, the Cartesian position is unknown (not 0, 0, 0), and
        // the session knows it is not homed from that first report.
        QVERIFY(s.countsKnown());
        QVERIFY(!s.positionKnown());
        QVERIFY(!s.position().cartesianKnown);
        QCOMPARE(s.homed(), Homed::No);
        QTRY_VERIFY_WITH_TIMEOUT(s.switches().known, 3000);
    }

    void alarmForgetsThePosition() {
        // After an emergency stop the robot is no longer homed: the alarm is the state, the
        // position is unknown again, the counts stay.
        RobotSession s(RobotProfile::thesisPrototype());
        QVERIFY(connectSim(s));
        QVERIFY(s.home());
        QVERIFY(waitIdle(s, 60000));
        QVERIFY(s.positionKnown());
        QVERIFY(s.emergencyStop());
        QTRY_COMPARE_WITH_TIMEOUT(s.state(), RobotState::Alarm, 3000);
        QVERIFY(s.requestPosition());
        QTRY_VERIFY_WITH_TIMEOUT(!s.positionKnown(), 3000);
        QCOMPARE(s.alarm().code, QStringLiteral("ESTOP"));
        QVERIFY(s.countsKnown());
        QCOMPARE(s.homed(), Homed::No);
    }

    void unknownFirmwareIsRefused() {
        // A device that answers ok to everything but never says what it is: not driven.
        RobotSession s(RobotProfile::thesisPrototype());
        QSignalSpy failed(&s, &RobotSession::connectionFailed);
        QSignalSpy up(&s, &RobotSession::connected);
        QVERIFY(s.connectTransport(std::make_unique<OkToEverything>()));
        QTRY_VERIFY_WITH_TIMEOUT(!failed.isEmpty(), 15000);
        QVERIFY(up.isEmpty());
        QCOMPARE(s.state(), RobotState::Disconnected);
        QVERIFY2(failed.at(0).at(0).toString().contains(QLatin1String("does not identify itself")),
                 qPrintable(failed.at(0).at(0).toString()));

        // One that names a firmware DeltaStudio does not know.
        QSignalSpy failed2(&s, &RobotSession::connectionFailed);
        QVERIFY(s.connectTransport(std::make_unique<OkToEverything>("Grbl 1.1h")));
        QTRY_VERIFY_WITH_TIMEOUT(!failed2.isEmpty(), 15000);
        QCOMPARE(s.state(), RobotState::Disconnected);
        QVERIFY2(failed2.at(0).at(0).toString().contains(
                     QLatin1String("runs \"Grbl 1.1h\", which DeltaStudio does not know")),
                 qPrintable(failed2.at(0).at(0).toString()));
        QVERIFY(up.isEmpty());
    }

    void workspaceRefusalSendsNothing() {
        RobotSession s(RobotProfile::thesisPrototype());
        QVERIFY(connectSim(s));
        QVERIFY(s.home());
        QVERIFY(waitIdle(s, 60000));
        const auto sent = s.protocol()->stats().linesSent;
        const Result r = s.moveTo(500, 0, 50, 20);
        QVERIFY(!r);
        QVERIFY2(r.message().startsWith(QLatin1String("cannot move: (500, 0, 50) is outside the workspace")),
                 qPrintable(r.message()));
        QCOMPARE(s.protocol()->stats().linesSent, sent);
        QCOMPARE(s.state(), RobotState::Idle);
    }

    void notHomedIsKnownFromTheFirstReportAndRefusedLocally() {
        RobotSession s(RobotProfile::thesisPrototype());
        QVERIFY(connectSim(s));
        const Eigen::Vector3d home = homeOf(s);
        const auto sent = s.protocol()->stats().linesSent;
        const Result r = s.moveTo(home.x(), home.y(), home.z() - 50, 20);
        QVERIFY(!r);
        QCOMPARE(r.message(), QStringLiteral("cannot move: not homed (home first)"));
        QCOMPARE(s.protocol()->stats().linesSent, sent);
        QCOMPARE(s.state(), RobotState::Idle);
    }

    void homesThenMovesThenRefusesWhileBusy() {
        RobotSession s(RobotProfile::thesisPrototype());
        QVERIFY(connectSim(s));
        QVERIFY(s.home());
        QCOMPARE(s.state(), RobotState::Homing);
        const Result busy = s.moveTo(0, 0, 100, 20);
        QVERIFY(!busy);
        QCOMPARE(busy.message(), QStringLiteral("cannot move: the robot is homing"));
        QVERIFY(waitIdle(s, 60000));
        QCOMPARE(s.homed(), Homed::Yes);
        const Eigen::Vector3d home = homeOf(s);
        QSignalSpy pos(&s, &RobotSession::positionChanged);
        QVERIFY(s.moveTo(10, -5, home.z() - 60, 50));
        QVERIFY(waitIdle(s));
        QTRY_VERIFY_WITH_TIMEOUT(std::abs(s.position().zMm - (home.z() - 60)) < 0.05, 3000);
        QVERIFY(std::abs(s.position().xMm - 10) < 0.05);
    }

    void jogRightAfterHomingStartsFromTheHomedPosition() {
        // The session turns Idle after homing only with a fresh position report: a jog sent the
        // moment it does is checked from the homed position, not from the report before G28.
        RobotSession s(RobotProfile::thesisPrototype());
        QVERIFY(connectSim(s));
        const Eigen::Vector3d home = homeOf(s);
        QVERIFY2(!s.positionKnown(), "a position is known before homing");
        std::optional<Result> jog;
        double zAtIdle = 0;
        connect(&s, &RobotSession::stateChanged, this, [&](RobotState st) {
            if (st == RobotState::Idle && !jog && s.homed() == Homed::Yes) {
                zAtIdle = s.position().zMm;
                jog = s.jogBy(0, 0, -(home.z() - 10), 5); // down to z ≈ 5: refused from any stale z below the park
            }
        });
        QVERIFY(s.home());
        QTRY_VERIFY_WITH_TIMEOUT(jog.has_value(), 60000);
        // G28 parks the runners 5 mm below their switches (docs/protocol.md): the effector 5 mm
        // below the home position.
        QVERIFY2(std::abs(zAtIdle - (home.z() - 5)) < 0.05,
                 qPrintable(QStringLiteral("z %1 at Idle, home %2").arg(zAtIdle).arg(home.z())));
        QVERIFY2(*jog, qPrintable(jog->message()));
    }

    void continuousJogStopsOnRelease() {
        RobotSession s(RobotProfile::thesisPrototype());
        QVERIFY(connectSim(s));
        QVERIFY(s.home());
        QVERIFY(waitIdle(s, 60000));
        QVERIFY(!s.jogStop());
        const double z0 = s.position().zMm;
        const Eigen::Vector3d from(s.position().xMm, s.position().yMm, z0);
        const SegmentCheck edge = s.kinematics().checkSegment(from, from + Eigen::Vector3d(0, 0, -2000));
        const double toEdge = edge.ok ? 2000 : edge.t * 2000;
        QVERIFY(s.jogStart(0, 0, -1, 5));
        QCOMPARE(s.state(), RobotState::Jogging);
        QVERIFY(!s.jogStart(0, 0, -1, 5));
        QTest::qWait(300);
        QVERIFY(s.jogStop());
        QVERIFY(waitIdle(s));
        QVERIFY(s.requestPosition());
        QTest::qWait(200);
        const double moved = z0 - s.position().zMm;
        // It moved, and stopped well before the end of the long move (the workspace edge).
        QVERIFY2(moved > 0.2 && moved < toEdge - 5, qPrintable(QStringLiteral("%1 of %2").arg(moved).arg(toEdge)));
        // Absolute mode is back after the cancel: an absolute move lands where it says.
        QVERIFY(s.moveTo(0, 0, z0 - 30, 50));
        QVERIFY(waitIdle(s));
        QTRY_VERIFY_WITH_TIMEOUT(std::abs(s.position().zMm - (z0 - 30)) < 0.05, 3000);
    }

    void stepCaptureIsParsedAndChecked() {
        RobotSession s(RobotProfile::thesisPrototype());
        QVERIFY(connectSim(s));
        QVERIFY(s.home());
        QVERIFY(waitIdle(s, 60000));
        QSignalSpy captured(&s, &RobotSession::stepCaptured);
        QSignalSpy failed(&s, &RobotSession::captureFailed);
        QVERIFY(s.captureStep(1, 200, 200, 2));
        QTRY_VERIFY_WITH_TIMEOUT(captured.count() + failed.count() > 0, 20000);
        QVERIFY2(failed.isEmpty(), failed.isEmpty() ? "" : qPrintable(failed.at(0).at(0).toString()));
        const StepCapture cap = captured.at(0).at(0).value<StepCapture>();
        QCOMPARE(cap.column, 1);
        QCOMPARE(cap.stepCounts, 200);
        QVERIFY(cap.samples.size() >= 50);
        QCOMPARE(cap.sampleIntervalUs, 2000.0);
    }

    void parsers() {
        RobotPosition p;
        QVERIFY(parsePosition(QStringLiteral("X:1.50 Y:-2.25 Z:300.00 Count A:10 B:-20 C:30"), p));
        QCOMPARE(p.xMm, 1.5);
        QCOMPARE(p.yMm, -2.25);
        QCOMPARE(p.counts[1], -20);
        QVERIFY(p.cartesianKnown);
        QVERIFY(!parsePosition(QStringLiteral("X:1.50 Y:-2.25"), p));
        QVERIFY(parsePosition(QStringLiteral("X:? Y:? Z:? Count A:7 B:-8 C:9"), p));
        QVERIFY(!p.cartesianKnown);
        QCOMPARE(p.counts[2], 9);
        QVERIFY(!parsePosition(QStringLiteral("X:? Y:2 Z:? Count A:7 B:-8 C:9"), p));
        ColumnGains g;
        QVERIFY(parseGains(QStringLiteral("echo:M301 C2 P1.5000 I0.2000 D0.0100 F12.00 V0.5000"), g));
        QCOMPARE(g.column, 2);
        QCOMPARE(g.kp, 1.5);
        QCOMPARE(g.frictionPwm, 12.0);

        QStringList lines{QStringLiteral("CAP:BEGIN C0 N2 DT1000 S100"), QStringLiteral("CAP:0,0,100,0,255"),
                          QStringLiteral("CAP:1,1000,100,12,200")};
        std::uint16_t crc = portable::kCrc16Init;
        for (int i = 1; i < 3; ++i) {
            const QByteArray b = lines[i].toLatin1();
            crc = portable::crc16Ccitt(b.constData(), std::size_t(b.size()), crc);
        }
        StepCapture cap;
        QVERIFY(parseCapture(
            lines + QStringList{QStringLiteral("CAP:END CRC%1").arg(crc, 4, 16, QLatin1Char('0')).toUpper()}, cap));
        QCOMPARE(int(cap.samples.size()), 2);
        QCOMPARE(cap.samples[1].position, 12);
        const Result bad = parseCapture(
            lines + QStringList{QStringLiteral("CAP:END CRC%1").arg(crc ^ 1, 4, 16, QLatin1Char('0'))}, cap);
        QVERIFY(!bad);
        QVERIFY2(bad.message().contains(QLatin1String("CRC mismatch")), qPrintable(bad.message()));
        QVERIFY(!parseCapture(lines, cap));

        AutotuneResult a;
        QVERIFY(parseAutotune({QStringLiteral("echo:autotune C1 Ku:2.5000 Tu:0.1200 amplitude:40.0"),
                               QStringLiteral("echo:autotune suggests M301 C1 P1.5000 I25.0000 D0.0225 (applied)")},
                              a));
        QCOMPARE(a.column, 1);
        QCOMPARE(a.ku, 2.5);
        QVERIFY(a.applied);

        ExecReport x;
        QVERIFY(parseExecReport(QStringLiteral("echo:exec T42 J17 P250"), x));
        QCOMPARE(x.tag, 42);
        QCOMPARE(x.line, quint64(17));
        QCOMPARE(x.perMille, 250);
        QVERIFY(x.event == ExecReport::Event::None && !x.finished());
        QVERIFY(parseExecReport(QStringLiteral("echo:exec T42 J18 P1000"), x));
        QVERIFY(x.finished());
        QVERIFY(parseExecReport(QStringLiteral("echo:exec T42 J18 P512 stopped"), x));
        QVERIFY(x.event == ExecReport::Event::Stopped);
        QVERIFY(parseExecReport(QStringLiteral("echo:exec T42 J3 P0 alarm"), x));
        QVERIFY(x.event == ExecReport::Event::Alarm);
        for (const char* wrong : {"echo:exec T42 J17", "echo:exec T42 J17 P1001", "echo:exec T42 J-1 P0",
                                  "echo:exec T42 J17 P5 later", "echo:exec J17 T42 P5", "echo:M1108 T42 J17 S1"})
            QVERIFY2(!parseExecReport(QLatin1String(wrong), x), wrong);

        AutotuneSample t;
        QVERIFY(parseAutotuneSample(QStringLiteral("echo:autotune sample C2 T1250 P-1532 O-80"), t));
        QCOMPARE(t.column, 2);
        QCOMPARE(t.timeS, 1.25);
        QCOMPARE(t.positionCounts, -1532);
        QCOMPARE(t.output, -80);
        for (const char* wrong :
             {"echo:autotune sample C3 T1 P2 O3", "echo:autotune sample C0 T1 P2", "echo:autotune sample C0 T-1 P2 O3",
              "echo:autotune sample C0 Tx P2 O3", "echo:autotune C1 Ku:2.5000 Tu:0.1200 amplitude:40.0"})
            QVERIFY2(!parseAutotuneSample(QLatin1String(wrong), t), wrong);
    }

    // The limits the firmware plans with are read when connecting (M503) and again after M1105.
    void machineMotionIsReadFromTheFirmware() {
        RobotSession s(RobotProfile::thesisPrototype());
        QVERIFY(!s.machineMotion());
        QVERIFY(!s.machineMotionUnknown().isEmpty());
        QVERIFY(connectSim(s));
        QVERIFY(QTest::qWaitFor([&] { return !s.machineMotionPending(); }, 5000));
        QVERIFY2(s.machineMotion().has_value(), qPrintable(s.machineMotionUnknown()));
        const MachineMotion m = *s.machineMotion();
        QCOMPARE(m.limits.maxSpeedMmPerS, 6.0f); // the firmware's defaults (firmware/core/settings.cpp)
        QCOMPARE(m.limits.accelMmPerS2, 50.0f);
        QCOMPARE(m.limits.junctionDeviationMm, 0.05f);
        QCOMPARE(m.limits.runnerMaxMmPerS, 6.0f);
        QCOMPARE(m.plannerSlots, 8); // the host board's DELTA_FW_PLANNER_SLOTS
        QCOMPARE(m.geometry.column[0].axisY, 150.0f);
        QCOMPARE(m.geometry.column[1].axisX, 135.0f);
        QCOMPARE(m.geometry.column[2].linkMm, 230.0f);
        QCOMPARE(m.settleS, 0.1);
        QVERIFY(s.sendRaw(QStringLiteral("M1105 V4.5 R7")));
        QVERIFY(QTest::qWaitFor([&] { return !s.machineMotionPending() && s.machineMotion(); }, 5000));
        QCOMPARE(s.machineMotion()->limits.maxSpeedMmPerS, 4.5f);
        QCOMPARE(s.machineMotion()->limits.runnerMaxMmPerS, 7.0f);
    }

    void machineMotionParserNamesWhatIsMissing() {
        const QStringList full = {
            QStringLiteral("echo:M665 C0 X0.000 Y150.000 H520.000 L230.000 K61.3497 A0.00 B420.00"),
            QStringLiteral("echo:M665 C1 X135.000 Y-80.000 H520.000 L230.000 K61.3497 A0.00 B420.00"),
            QStringLiteral("echo:M665 C2 X-130.000 Y-86.000 H510.000 L230.000 K61.3497 A0.00 B420.00"),
            QStringLiteral("echo:M665 T75.00 S10.00 Z0.00"),
            QStringLiteral("echo:M1105 V6.00 A50.00 J0.050 R6.00 H6.00 L2.00 I1"),
            QStringLiteral("echo:M1106 T6 S100 E2000 D120 W400")};
        MachineMotion m;
        QString why;
        QVERIFY(parseMachineMotion(full, 6, m, &why));
        QCOMPARE(m.plannerSlots, 6);
        QCOMPARE(m.geometry.column[2].heightMm, 510.0f);
        QCOMPARE(m.settleS, 0.1);
        QStringList noLimits = full;
        noLimits.removeAt(4);
        QVERIFY(!parseMachineMotion(noLimits, 6, m, &why));
        QVERIFY2(why.contains(QLatin1String("no M1105")), qPrintable(why));
        QStringList noColumn = full;
        noColumn.removeAt(1);
        QVERIFY(!parseMachineMotion(noColumn, 6, m, &why));
        QVERIFY2(why.contains(QLatin1String("M665 C1")), qPrintable(why));
        QVERIFY(!parseMachineMotion(full, -1, m, &why));
        QVERIFY2(why.contains(QLatin1String("planner size")), qPrintable(why));
        QStringList zeroAccel = full;
        zeroAccel[4] = QStringLiteral("echo:M1105 V6.00 A0.00 J0.050 R6.00");
        QVERIFY(!parseMachineMotion(zeroAccel, 6, m, &why));
        QVERIFY2(why.contains(QLatin1String("acceleration A")), qPrintable(why));
    }

private:
    static Eigen::Vector3d homeOf(const RobotSession& s) {
        const Kinematics& k = s.kinematics();
        Drops d;
        for (int i = 0; i < 3; ++i)
            d[i] = k.profile().columns[std::size_t(i)].minDropMm;
        return k.forward(d).value_or(Eigen::Vector3d(0, 0, 300));
    }
};

QTEST_GUILESS_MAIN(TstRobotSession)
#include "tst_robot_session.moc"
