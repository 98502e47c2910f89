// JobStreamer against the in-process simulated robot (the real firmware core and plant): a job the check refuses
// sends nothing; a streamer destroyed while its job's commands are in the session's hands, here while an abort waits
// for the robot's stop report, leaves nothing behind that calls into it, and the session free for the next job.
#include "device/job_streamer.h"
#include "device/sim_transport.h"
#include "sim_session.h"

#include <QSignalSpy>
#include <QTest>

using namespace delta;
using namespace delta::device;

namespace {

bool connectSim(RobotSession& s) {
    SimTransport::Options o;
    o.speed = 5; // simulated seconds per wall second
    return connectInProcess(s, o);
}

// Homing, then slow moves: the job is still running when it is aborted.
QByteArray slowJob() {
    QByteArray job = "G28\nG90\n";
    for (int i = 0; i < 40; ++i)
        job += QByteArray("G1 X") + QByteArray::number(i % 2 ? 20 : -20) + " Y0 Z250 F600\n";
    return job;
}

} // namespace

class TstJobStreamer : public QObject {
    Q_OBJECT
private slots:
    void refusedJobSendsNothing() {
        // Against the in-process robot (the real firmware core): the streamer refuses the job
        // before its first byte; nothing runs. The same line sent alone is what the firmware refuses.
        RobotSession session(RobotProfile::thesisPrototype());
        SimTransport::Options o;
        o.config.instantMotion = true;
        QVERIFY(connectInProcess(session, o));
        auto* sim = qobject_cast<SimTransport*>(session.transport());
        QVERIFY(sim && sim->robot());
        QStringList executed;
        sim->robot()->setExecutedLineHandler([&](const std::string& l) { executed << QString::fromStdString(l); });
        const auto sentBefore = session.protocol()->stats().linesSent;
        JobStreamer streamer(&session);
        const Result r = streamer.runText("G28\nG4 P99999999\nG1 X0 Y0 Z250 F600\n", QStringLiteral("dwell.gcode"));
        QVERIFY(!r);
        QVERIFY2(r.message().contains(QLatin1String("line 2: 'G4 P99999999': field P: G4: dwell must be 0..3600 s")),
                 qPrintable(r.message()));
        QCOMPARE(session.protocol()->stats().linesSent, sentBefore);
        QTest::qWait(100);
        QVERIFY2(executed.isEmpty(), qPrintable(executed.join(QLatin1Char('|'))));
        QSignalSpy lines(&session, &RobotSession::consoleLine);
        QVERIFY(session.sendRaw(QStringLiteral("G4 P99999999")));
        QVERIFY(QTest::qWaitFor(
            [&] {
                for (const QList<QVariant>& l : lines)
                    for (const QVariant& v : l)
                        if (v.toString().contains(QLatin1String("Error:G4: dwell must be 0..3600 s")))
                            return true;
                return false;
            },
            5000));
    }

    void destroyedWhileTheAbortsStopReportIsPending() {
        RobotSession session(RobotProfile::thesisPrototype());
        QVERIFY(connectSim(session));
        QVERIFY2(session.firmware().execReport && session.firmware().jobLineCount,
                 "the simulated firmware reports the line it executes: the abort waits for its stop report");
        auto* sim = qobject_cast<SimTransport*>(session.transport());
        QVERIFY(sim && sim->robot());
        QStringList executed;
        sim->robot()->setExecutedLineHandler([&](const std::string& l) { executed << QString::fromStdString(l); });

        auto streamer = std::make_unique<JobStreamer>(&session);
        QSignalSpy aborted(streamer.get(), &JobStreamer::aborted);
        QVERIFY(streamer->runText(slowJob(), QStringLiteral("slow.gcode")));
        QVERIFY2(QTest::qWaitFor([&] { return streamer->progress().executingLine >= 5; }, 60000),
                 qPrintable(QStringLiteral("state %1, line %2, %3")
                                .arg(int(streamer->state()))
                                .arg(streamer->progress().executingLine)
                                .arg(streamer->failure())));
        QCOMPARE(session.state(), RobotState::Running);
        QVERIFY(streamer->abort());
        // The quick stop is out; the robot's stop report and the replies to the commands in flight are not in yet.
        QCOMPARE(streamer->state(), JobStreamer::State::Aborted);
        QVERIFY(aborted.isEmpty());
        streamer.reset();

        // The replies, the stop report and the end timer's time pass with no streamer to take them.
        QTest::qWait(4000);
        QVERIFY2(
            QTest::qWaitFor([&] { return session.state() == RobotState::Idle && session.protocol()->isIdle(); }, 10000),
            robotStateName(session.state()));
        // The job's modes are off again (M1107 S0, M1108 S0 after the abort): the next command runs as it is.
        const qsizetype before = executed.size();
        QVERIFY(session.sendRaw(QStringLiteral("M114")));
        QVERIFY(QTest::qWaitFor([&] { return session.protocol()->isIdle(); }, 5000));
        QVERIFY2(executed.mid(before).contains(QStringLiteral("M114")), qPrintable(executed.join(QLatin1Char('|'))));

        // And the session takes the next job.
        JobStreamer next(&session);
        QSignalSpy finished(&next, &JobStreamer::finished);
        QVERIFY(next.runText("G90\nG1 X0 Y0 Z250 F3000\n", QStringLiteral("next.gcode")));
        QVERIFY(finished.wait(20000) || finished.count() == 1);
    }
};

QTEST_GUILESS_MAIN(TstJobStreamer)
#include "tst_job_streamer.moc"
