// The stock Marlin 2.x delta dialect: its report forms parsed from the real transcript's lines, and a RobotSession
// driving the scripted fake firmware (tests/support/scripted_firmware.h, the transcript as its data) over a real pty:
// version, position and switches before and after homing, refusals before sending, the firmware's own refusals, the
// M503 report read at connect, and a 500-move job streamed ahead on the oks' P/B.
#include "device/dialect.h"
#include "device/marlin_replies.h"
#include "device/robot_geometry.h"
#include "device/robot_session.h"
#include "scripted_firmware.h"
#include "sim_session.h"

#include <QElapsedTimer>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>

using namespace delta;
using namespace delta::device;

namespace {
// Every reply line of the transcript's exchanges that sent `command`.
QStringList repliesTo(const MarlinTranscript& t, const QString& command) {
    QStringList out;
    for (const auto& e : t.exchanges)
        if (e.sent == command)
            out += e.replies;
    return out;
}

bool waitFor(const std::function<bool()>& done, int timeoutMs) {
    QElapsedTimer clock;
    clock.start();
    while (!done()) {
        if (clock.elapsed() > timeoutMs)
            return false;
        QCoreApplication::processEvents(QEventLoop::AllEvents, 5);
        QThread::msleep(1);
    }
    return true;
}

// The 500-move job: a spiral of short moves about the axis, the same lines for each run.
QStringList fiveHundredMoves() {
    QStringList job;
    for (int i = 0; i < 500; ++i) {
        const double a = i * 0.1, r = 10 + 0.1 * (i % 100);
        job << QStringLiteral("G1 X%1 Y%2 Z%3 F6000")
                   .arg(QString::number(r * std::cos(a), 'f', 2), QString::number(r * std::sin(a), 'f', 2),
                        QString::number(100 + (i % 7), 'f', 2));
    }
    return job;
}
} // namespace

class TestMarlinDialect : public QObject {
    Q_OBJECT
    MarlinTranscript transcript_;
    QTemporaryDir dir_;

    struct Rig {
        std::unique_ptr<ScriptedFirmware> fw;
        std::unique_ptr<RobotSession> session;
    };
    // The fake on a pty and a session connected to it.
    bool connectRig(Rig& rig, ScriptedFirmware::Options o, QString* error) {
        rig.fw = std::make_unique<ScriptedFirmware>(transcript_, o);
        if (!rig.fw->start(dir_.filePath(QStringLiteral("marlin")), error))
            return false;
        rig.session = std::make_unique<RobotSession>(RobotProfile::thesisPrototype());
        if (!connectSession(*rig.session, rig.fw->linkPath(), 10000)) {
            *error = QStringLiteral("no connection to the scripted Marlin");
            return false;
        }
        // The reads at connect (M114, M119, M503) are in.
        if (!waitFor([&] { return rig.session->settled() && rig.session->settingsAtConnect().has_value(); }, 5000)) {
            *error = QStringLiteral("the reads at connect did not finish");
            return false;
        }
        return true;
    }

    // Streams the job through sendTracked; returns the wall time (ms) or -1 with the failure in *error.
    qint64 stream(Rig& rig, const QStringList& job, QString* error) {
        if (Result r = rig.session->beginJob(); !r) {
            *error = r.message();
            return -1;
        }
        int done = 0, failed = 0;
        QElapsedTimer clock;
        clock.start();
        for (const QString& line : job)
            if (rig.session->sendTracked(line, [&](const CommandReply& r) { ++(r.accepted ? done : failed); }) == 0) {
                *error = QStringLiteral("not queued: ") + line;
                return -1;
            }
        const bool finished = waitFor([&] { return done + failed == int(job.size()); }, 60000);
        rig.session->endJob();
        if (!finished || failed > 0) {
            *error = QStringLiteral("%1 lines done, %2 failed of %3").arg(done).arg(failed).arg(job.size());
            return -1;
        }
        return clock.elapsed();
    }

private slots:
    void initTestCase() {
        QString error;
        QVERIFY2(MarlinTranscript::load(MarlinTranscript::defaultPath(), transcript_, &error), qPrintable(error));
        QVERIFY(dir_.isValid());
    }

    void theDialectIsChosenFromTheFirmwareName() {
        const QStringList m115 = repliesTo(transcript_, QStringLiteral("M115"));
        QVERIFY(!m115.isEmpty() && m115[0].startsWith(QLatin1String("FIRMWARE_NAME:Marlin")));
        const QString name = m115[0].mid(14, m115[0].indexOf(QLatin1String(" SOURCE_CODE_URL:")) - 14);
        QCOMPARE(Dialect::fromFirmwareName(name).kind(), DialectKind::Marlin);
        QCOMPARE(Dialect::fromFirmwareName(name).name(), QStringLiteral("Marlin 2.x delta"));
        QCOMPARE(Dialect::fromFirmwareName(QStringLiteral("DeltaStudio 0.1.0 (board:host)")).kind(),
                 DialectKind::DeltaStudio);
        QCOMPARE(Dialect::fromFirmwareName(QStringLiteral("Repetier_1.0")).kind(), DialectKind::Unknown);
        QCOMPARE(Dialect(DialectKind::Marlin).lacks(RobotOperation::RunnerJog),
                 QStringLiteral("this firmware has no single-runner jog (M1104)"));
        QVERIFY(Dialect(DialectKind::Marlin).lacks(RobotOperation::Home).isEmpty());
        QVERIFY(Dialect(DialectKind::DeltaStudio).lacks(RobotOperation::RunnerJog).isEmpty());
    }

    void marlinReportLinesParse() {
        // Every M114 reply of the transcript: the glued counts read, the position as printed.
        int positions = 0;
        for (const QString& l : repliesTo(transcript_, QStringLiteral("M114"))) {
            RobotPosition p;
            if (l.startsWith(QLatin1String("ok")))
                continue;
            QVERIFY2(marlin::parsePosition(l, p), qPrintable(l));
            QCOMPARE(p.xMm, 0.0);
            QVERIFY(p.zMm == 250.0 || p.zMm == 100.0);
            QCOMPARE(p.counts[0], p.zMm == 250.0 ? 35497 : 23497);
            QCOMPARE(p.counts[1], p.counts[0]);
            QCOMPARE(p.counts[2], p.counts[0]);
            ++positions;
        }
        QCOMPARE(positions, 3);
        RobotPosition p;
        QVERIFY(marlin::parsePosition(QStringLiteral("X:1.50 Y:-2.25 Z:250.00 E:0.00 Count A:35497B:35496C:-12"), p));
        QCOMPARE(p.yMm, -2.25);
        QCOMPARE(p.counts[2], -12);
        QVERIFY(!marlin::parsePosition(QStringLiteral("X:0.00 Y:0.00 Z:250.00 Count A:35497B:35497"), p));
        QVERIFY(!marlin::parsePosition(QStringLiteral("X:0.00 Y:0.00 Z:250.00 Q:1 Count A:1B:2C:3"), p));
        // Our report form is not Marlin's and the other way round.
        QVERIFY(!marlin::parsePosition(QStringLiteral("X:0.000 Y:0.000 Z:300.000 Count A:1 B:2 C:x"), p));

        SwitchStates sw;
        QVERIFY(Dialect(DialectKind::Marlin).parseSwitches(repliesTo(transcript_, QStringLiteral("M119")), sw));
        QVERIFY(sw.known);
        const QStringList before = transcript_.exchanges[3].replies; // the M119 before G28
        QCOMPARE(transcript_.exchanges[3].sent, QStringLiteral("M119"));
        QVERIFY(Dialect(DialectKind::Marlin).parseSwitches(before, sw));
        QCOMPARE(sw.triggered, (std::array<bool, 3>{false, false, false}));
        QVERIFY(!Dialect(DialectKind::Marlin).parseSwitches({QStringLiteral("x_max: open")}, sw));
        int column = -1;
        bool triggered = false;
        QVERIFY(marlin::parseSwitchLine(QStringLiteral("z_max: TRIGGERED"), column, triggered));
        QCOMPARE(column, 2);
        QVERIFY(triggered);
        QVERIFY(!marlin::parseSwitchLine(QStringLiteral("z_probe: open"), column, triggered));

        QCOMPARE(Dialect::unknownCommandRefusal(repliesTo(transcript_, QStringLiteral("M1104 C0 D5")).value(0)),
                 QStringLiteral("Unknown command: \"M1104 C0 D5\""));
        QVERIFY(Dialect::unknownCommandRefusal(QStringLiteral("echo:busy: processing")).isEmpty());
    }

    void connectReadsVersionPositionSwitchesAndSettings() {
        Rig rig;
        QString error;
        QVERIFY2(connectRig(rig, {}, &error), qPrintable(error));
        RobotSession& s = *rig.session;
        QCOMPARE(s.dialect().kind(), DialectKind::Marlin);
        QCOMPARE(s.firmware().protocolVersion, QStringLiteral("1.0"));
        QVERIFY(!s.protocol()->crcActive());
        // Marlin printed Z:250 before homing: a position it does not know. The counts are real.
        QVERIFY(s.countsKnown());
        QVERIFY(!s.positionKnown());
        QVERIFY(!s.position().cartesianKnown);
        QCOMPARE(s.position().counts[0], 35497);
        QCOMPARE(s.homed(), Homed::No);
        QVERIFY(s.switches().known);
        QCOMPARE(s.switches().triggered, (std::array<bool, 3>{false, false, false}));
        // The M503 report as the firmware sent it, for the geometry (core/profile/marlin_geometry).
        const QStringList m503 = *s.settingsAtConnect();
        QVERIFY2(m503.contains(QStringLiteral("echo:  M665 L230.00 R124.00 H250.00 S200.00 X0.00 Y0.00 Z0.00 A0.00 "
                                              "B0.00 C0.00")),
                 qPrintable(m503.join('\n')));
        QVERIFY(m503.contains(QStringLiteral("echo:  M666 X0.00 Y0.00 Z0.00")));
        QVERIFY(!s.machineMotion().has_value());
        QVERIFY(s.machineMotionUnknown().contains(QLatin1String("Marlin")));
        QCOMPARE(rig.fw->commands(), (QStringList{"M115", "M114", "M119", "M503"}));
    }

    void notHomedUntilWeHomeThenPositionAndSwitchesRead() {
        Rig rig;
        QString error;
        QVERIFY2(connectRig(rig, {}, &error), qPrintable(error));
        RobotSession& s = *rig.session;
        // The robot's own geometry from the M503 read at connect (device/robot_geometry): (0, 0, 100) is inside it.
        const RobotGeometry g = robotGeometryFromReport(s.firmware().firmwareName, *s.settingsAtConnect());
        QVERIFY2(g.profile.has_value(), qPrintable(g.why));
        s.setProfile(*g.profile);
        const int before = int(rig.fw->commands().size());
        Result r = s.moveTo(0, 0, 100, 50);
        QVERIFY(!r);
        QVERIFY2(r.message().contains(QLatin1String("not homed")), qPrintable(r.message()));
        r = s.jogBy(0, 0, -5, 10);
        QVERIFY2(!r && r.message().contains(QLatin1String("not homed")), qPrintable(r.message()));
        QCOMPARE(int(rig.fw->commands().size()), before); // nothing sent

        QVERIFY(s.home());
        QVERIFY(waitFor([&] { return s.settled(); }, 10000));
        QCOMPARE(s.homed(), Homed::Yes);
        QVERIFY(s.positionKnown());
        QCOMPARE(s.position().zMm, 250.0);
        QVERIFY(s.requestSwitches());
        QVERIFY(waitFor([&] { return s.settled(); }, 5000));
        QCOMPARE(s.switches().triggered, (std::array<bool, 3>{true, true, true}));

        // The transcript's move to Z 100 (G90, G1 X0 Y0 Z100 F3000, M400, then the session's M114).
        QVERIFY(s.moveTo(0, 0, 100, 50));
        QVERIFY(waitFor([&] { return s.settled(); }, 5000));
        QVERIFY2(rig.fw->commands().contains(QStringLiteral("G1 X0 Y0 Z100 F3000")),
                 qPrintable(rig.fw->commands().join('\n')));
        QCOMPARE(s.position().zMm, 100.0);
        QVERIFY(s.position().cartesianKnown);
        QCOMPARE(s.position().counts[0], 23497);
    }

    void missingCommandsAreRefusedBeforeSendingAndUnknownOnesFail() {
        Rig rig;
        QString error;
        QVERIFY2(connectRig(rig, {}, &error), qPrintable(error));
        RobotSession& s = *rig.session;
        const QStringList sentBefore = rig.fw->commands();
        const auto refused = [](const Result& r, const char* what) {
            return !r && r.kind() == Failure::Refused && r.message().contains(QLatin1String(what));
        };
        QVERIFY(refused(s.jogRunner(0, 5, 10), "this firmware has no single-runner jog (M1104)"));
        QVERIFY(refused(s.gripper(90), "this firmware has no servo gripper (M280"));
        QVERIFY(refused(s.requestGains(0), "this firmware has no column PID gains (M301"));
        QVERIFY(refused(s.captureStep(0, 100, 200), "this firmware has no step-response capture (M1101)"));
        QVERIFY(refused(s.autotune(0, 80, 4, 4, false), "this firmware has no column relay autotune"));
        QVERIFY(refused(s.requestJobLineCount([](const JobLineCount&, const QString&) {}), "(M1108)"));
        QCOMPARE(rig.fw->commands(), sentBefore);

        // Typed at a console: the firmware's own refusal fails the command with its text.
        QSignalSpy failed(&s, &RobotSession::commandFailed);
        QVERIFY(s.sendRaw(QStringLiteral("M1104 C0 D5")));
        QVERIFY(s.sendRaw(QStringLiteral("M280 P0 S90")));
        QVERIFY(s.sendRaw(QStringLiteral("G91")));
        QVERIFY(waitFor([&] { return s.settled(); }, 5000));
        QCOMPARE(failed.size(), 2);
        QCOMPARE(failed[0][0].toString(), QStringLiteral("M1104 C0 D5"));
        QCOMPARE(failed[0][1].toString(), QStringLiteral("Unknown command: \"M1104 C0 D5\""));
        QCOMPARE(failed[1][1].toString(), QStringLiteral("Unknown command: \"M280 P0 S90\""));
    }

    void anEmergencyStopHaltsMarlinAndSaysSo() {
        Rig rig;
        QString error;
        QVERIFY2(connectRig(rig, {}, &error), qPrintable(error));
        RobotSession& s = *rig.session;
        QSignalSpy alarm(&s, &RobotSession::alarmRaised);
        QVERIFY(s.emergencyStop());
        QVERIFY(waitFor([&] { return !alarm.isEmpty(); }, 5000));
        QCOMPARE(s.state(), RobotState::Alarm);
        QCOMPARE(s.alarm().code, QStringLiteral("HALTED"));
        QCOMPARE(s.alarm().text, QStringLiteral("Printer halted. kill() called!"));
    }

    void aJobStreamsAheadOnTheOksPandB() {
        const QStringList job = fiveHundredMoves();
        qint64 ms[2] = {0, 0};
        int inFlight[2] = {0, 0};
        for (const bool advanced : {true, false}) {
            Rig rig;
            QString error;
            ScriptedFirmware::Options o;
            o.advancedOk = advanced;
            QVERIFY2(connectRig(rig, o, &error), qPrintable(error));
            const int already = int(rig.fw->taken().size());
            ms[advanced] = stream(rig, job, &error);
            QVERIFY2(ms[advanced] >= 0, qPrintable(error));
            // The fake's log: every job line once, in order, numbered one after the other.
            const std::vector<ScriptedFirmware::Taken>& taken = rig.fw->taken();
            QCOMPARE(int(taken.size()) - already, int(job.size()));
            int most = 0;
            for (int i = 0; i < int(job.size()); ++i) {
                const ScriptedFirmware::Taken& t = taken[std::size_t(already + i)];
                QCOMPARE(t.command, job[i]);
                QCOMPARE(t.number, taken[std::size_t(already)].number + i);
                most = std::max(most, t.inFlight);
            }
            QCOMPARE(rig.fw->framingRefusals(), 0);
            inFlight[advanced] = most;
            qInfo("%s: 500 moves in %lld ms, at most %d lines in flight (%d waiting in the receive buffer)",
                  advanced ? "ok N P B" : "bare ok", ms[advanced], most, rig.fw->maxWaitingLines());
        }
        // Ahead with P/B, within Marlin's command buffer (BUFSIZE 4: B3 when idle); one at a time without.
        QVERIFY2(inFlight[1] >= 2, qPrintable(QString::number(inFlight[1])));
        QVERIFY2(inFlight[1] <= ScriptedFirmware::kCommandSlots, qPrintable(QString::number(inFlight[1])));
        QCOMPARE(inFlight[0], 1);
        // With moves that take no time the round trip per line is the limit: the numbers, not asserted (a benchmark).
        for (const bool advanced : {true, false}) {
            Rig rig;
            QString error;
            ScriptedFirmware::Options o;
            o.advancedOk = advanced;
            o.moveMs = 0;
            QVERIFY2(connectRig(rig, o, &error), qPrintable(error));
            const qint64 t = stream(rig, job, &error);
            QVERIFY2(t >= 0, qPrintable(error));
            qInfo("moves of 0 ms, %s: 500 moves in %lld ms, at most %d lines in flight",
                  advanced ? "ok N P B" : "bare ok", t, rig.fw->maxInFlight());
        }
    }
};

QTEST_GUILESS_MAIN(TestMarlinDialect)
#include "tst_marlin_dialect.moc"
