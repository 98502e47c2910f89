// End-to-end: deltasim on a real pty, a real QSerialPort, RobotSession and JobStreamer — a 10,000-line job, the same
// through a faulty link that also drops out, refusals before sending.
#include "circle_job.h"
#include "pty_fault_proxy.h"
#include "sim_session.h"

#include "core/program/program_validation.h"
#include "device/job_streamer.h"
#include "device/robot_session.h"

#include <QElapsedTimer>
#include <QFile>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QTest>
#include <QTimer>

#include <cmath>

using namespace delta;
using namespace delta::device;

namespace {

// The commands the client sends on connecting (handshake, then the session's first queries, M503
// the motion limits a job's time is planned with), before any job line.
// (M115 twice: the second, in CRC framing, checks the switch and reads every capability checked.)
const QStringList kStartup{QStringLiteral("M110 N0"), QStringLiteral("M115"),   QStringLiteral("M1100 S1"),
                           QStringLiteral("M115"),    QStringLiteral("M114"),   QStringLiteral("M119"),
                           QStringLiteral("M503"),    QStringLiteral("M154 S1")};
// What a job adds around its lines: halt on refusal armed before, M400 and disarming after.
const QStringList kJobStart{QStringLiteral("M1107 S1")};
const QStringList kJobEnd{QStringLiteral("M400"), QStringLiteral("M1107 S0")};
// deltasim as fast as it goes, moves taking no time.
const QStringList kFastInstant{QStringLiteral("--fast"), QStringLiteral("--instant")};

// The executed lines without the job line count the streamer runs a job under (M1108 S1 T<tag> after
// M1107 S1, M1108 S0 after M400: its tag is random) when the firmware reports the line it executes.
QStringList withoutJobCount(QStringList lines) {
    lines.removeIf([](const QString& l) { return l.startsWith(QLatin1String("M1108")); });
    return lines;
}

QString writeFile(const QTemporaryDir& dir, const QString& name, const QByteArray& bytes) {
    const QString path = dir.filePath(name);
    QFile f(path);
    f.open(QIODevice::WriteOnly);
    f.write(bytes);
    return path;
}

// The last console lines of a session, kept in memory (tracing every line changes the timing).
class ConsoleRing : public QObject {
public:
    explicit ConsoleRing(RobotSession& s, int keep = 300) : keep_(keep) {
        clock_.start();
        connect(&s, &RobotSession::consoleLine, this, [this](bool out, const QString& t) {
            lines_ << QStringLiteral("%1 %2 %3").arg(clock_.elapsed(), 7).arg(out ? u'>' : u'<').arg(t);
            if (lines_.size() > keep_)
                lines_.removeFirst();
        });
    }
    QString tail() const { return lines_.join(QLatin1Char('\n')); }

private:
    int keep_;
    QElapsedTimer clock_;
    QStringList lines_;
};

// Waits for the job to end. A job that makes no progress for `stallMs` fails at once with the
// state of every layer and the last console lines, instead of running into ctest's timeout.
bool waitForJob(const JobStreamer& streamer, const RobotSession& session, const ConsoleRing& ring, int totalMs,
                int stallMs, QString* why) {
    QElapsedTimer total, still;
    total.start();
    still.start();
    quint64 lastDone = streamer.progress().commandsDone;
    quint64 lastBytes = session.protocol() ? session.protocol()->stats().bytesReceived : 0;
    for (;;) {
        const auto st = streamer.state();
        if (st == JobStreamer::State::Done || st == JobStreamer::State::Failed || st == JobStreamer::State::Aborted)
            return true;
        QTest::qWait(50);
        const LineProtocol* p = session.protocol();
        const quint64 done = streamer.progress().commandsDone;
        if (done != lastDone) {
            lastDone = done;
            lastBytes = p ? p->stats().bytesReceived : 0;
            still.restart();
        }
        if (still.elapsed() < stallMs && total.elapsed() < totalMs)
            continue;
        *why = QStringLiteral("job %1 after %2 ms (no progress for %3 ms): streamer state %4, %5 commands done; "
                              "session %6; protocol state %7, %8 queued, %9 in flight, confirmed N%10, "
                              "completed N%11, bytes in %12 (%13 new while stalled), resend requests %14, "
                              "timeouts %15 (the last console lines are above)")
                   .arg(still.elapsed() >= stallMs ? QStringLiteral("stalled") : QStringLiteral("too slow"))
                   .arg(total.elapsed())
                   .arg(still.elapsed())
                   .arg(int(st))
                   .arg(done)
                   .arg(QLatin1String(robotStateName(session.state())))
                   .arg(p ? int(p->state()) : -1)
                   .arg(p ? p->queuedCount() : -1)
                   .arg(p ? p->inFlightCount() : -1)
                   .arg(p ? p->confirmedLineNumber() : -1)
                   .arg(p ? p->completedLineNumber() : -1)
                   .arg(p ? p->stats().bytesReceived : 0)
                   .arg(p ? p->stats().bytesReceived - lastBytes : 0)
                   .arg(p ? p->stats().resendRequests : 0)
                   .arg(p ? p->stats().timeouts : 0);
        qInfo("the last console lines:\n%s", qPrintable(ring.tail()));
        return false;
    }
}

} // namespace

class TstStreaming : public QObject {
    Q_OBJECT
private slots:
    void tenThousandLinesArriveInOrder() {
        SimSession robot;
        QString error;
        QVERIFY2(robot.start(kFastInstant, &error), qPrintable(error));
        QVERIFY(robot.session.firmware().isDeltaStudio());
        QVERIFY(robot.session.protocol()->crcActive());

        QTemporaryDir dir;
        const QStringList job = circleJob(9999); // 10,000 lines with the G28
        QCOMPARE(job.size(), 10000);
        const QString path = writeFile(dir, QStringLiteral("job.gcode"), job.join(QLatin1Char('\n')).toLatin1() + "\n");
        JobStreamer streamer(&robot.session);
        QSignalSpy done(&streamer, &JobStreamer::finished);
        QSignalSpy failed(&streamer, &JobStreamer::failed);
        const Result r = streamer.runFile(path);
        QVERIFY2(r, qPrintable(r.message()));
        QCOMPARE(streamer.lastCheck().commands, quint64(10000));
        QTRY_VERIFY_WITH_TIMEOUT(done.count() + failed.count() > 0, 180000);
        QVERIFY2(failed.isEmpty(), qPrintable(streamer.failure()));
        QCOMPARE(streamer.progress().commandsDone, quint64(10000));
        QCOMPARE(robot.session.state(), RobotState::Idle);
        QTRY_VERIFY_WITH_TIMEOUT(withoutJobCount(robot.sim.executedLines()).size() >= kStartup.size() + job.size() + 3,
                                 5000);
        QCOMPARE(withoutJobCount(robot.sim.executedLines()), kStartup + kJobStart + job + kJobEnd);
    }

    void faultyLinkLosesNothingAndRunsNothingTwice() {
        DeltasimProcess sim;
        QString error;
        // Wall-clock time with instant motion: the link's faults, its bounce and the client's reply
        // timeouts all run on the wall clock, as on a real robot.
        QVERIFY2(sim.start({QStringLiteral("--instant")}, &error), qPrintable(error));
        QTemporaryDir dir;
        const QString link = dir.filePath(QStringLiteral("deltasim-proxy"));
        PtyFaultProxy proxy(sim.ptyPath(), link, 20261214);
        QVERIFY2(proxy.start(&error), qPrintable(error));

        RobotSession session(RobotProfile::thesisPrototype());
        LineProtocol::Options o;
        o.replyTimeoutMs = 400;
        session.setProtocolOptions(o);
        session.setAutoReconnect(10000, 100);
        ConsoleRing ring(session);
        QVERIFY(connectSession(session, link));
        QVERIFY(session.protocol()->crcActive());
        QTRY_VERIFY_WITH_TIMEOUT(session.protocol()->isIdle(), 5000);

        const QStringList job = circleJob(2999);
        const QString path = writeFile(dir, QStringLiteral("job.gcode"), job.join(QLatin1Char('\n')).toLatin1() + "\n");
        proxy.setFaults({0.002, 0.001});
        JobStreamer streamer(&session);
        QSignalSpy done(&streamer, &JobStreamer::finished);
        QSignalSpy failed(&streamer, &JobStreamer::failed);
        QSignalSpy interrupted(&session, &RobotSession::linkInterrupted);
        QSignalSpy resumed(&session, &RobotSession::linkResumed);
        bool bounced = false;
        connect(&streamer, &JobStreamer::progressed, this, [&](const JobProgress& p) {
            if (!bounced && p.commandsDone >= 1200) {
                bounced = true;
                proxy.bounce(300);
            }
        });
        const Result r = streamer.runFile(path);
        QVERIFY2(r, qPrintable(r.message()));
        QString why;
        if (!waitForJob(streamer, session, ring, 150000, 20000, &why))
            QFAIL(qPrintable(QStringLiteral("%1; the proxy forwarded %2 bytes to the client, %3 to deltasim")
                                 .arg(why)
                                 .arg(proxy.bytesToClient)
                                 .arg(proxy.bytesToTarget)));
        QVERIFY2(failed.isEmpty(), qPrintable(streamer.failure()));
        QVERIFY(bounced);
        QCOMPARE(interrupted.count(), 1);
        QCOMPARE(resumed.count(), 1);
        QVERIFY2(proxy.corrupted > 20 && proxy.dropped > 10,
                 qPrintable(QStringLiteral("%1 corrupted, %2 dropped").arg(proxy.corrupted).arg(proxy.dropped)));
        const auto& st = session.protocol()->stats();
        QVERIFY(st.resendRequests > 0 && st.linesResent > 0);
        qInfo("faults: %d corrupted, %d dropped, 1 bounce; %llu resend requests, %llu lines resent, %llu timeouts, "
              "%llu planner-full probes, %llu replies dropped",
              proxy.corrupted, proxy.dropped, (unsigned long long)st.resendRequests, (unsigned long long)st.linesResent,
              (unsigned long long)st.timeouts, (unsigned long long)st.plannerProbes,
              (unsigned long long)st.droppedReplies);
        QTRY_VERIFY_WITH_TIMEOUT(withoutJobCount(sim.executedLines()).size() >= kStartup.size() + job.size() + 3, 5000);
        QCOMPARE(withoutJobCount(sim.executedLines()), kStartup + kJobStart + job + kJobEnd);
    }

    void refusedLineStopsTheLinesSentAfterIt() {
        // Not homed: the firmware refuses the move; the gripper lines already on the wire behind
        // it (the window holds them all) must not run, and the job reports the refused line.
        SimSession robot;
        QString error;
        QVERIFY2(robot.start(kFastInstant, &error), qPrintable(error));
        QVERIFY(robot.session.firmware().haltOnRefusal);
        QStringList job{QStringLiteral("M280 P0 S10"), QStringLiteral("G1 X0 Y0 Z100 F600")};
        for (int i = 0; i < 10; ++i)
            job << QStringLiteral("M280 P0 S%1").arg(20 + i);
        QTemporaryDir dir;
        const QString path =
            writeFile(dir, QStringLiteral("unhomed.gcode"), job.join(QLatin1Char('\n')).toLatin1() + "\n");
        JobStreamer streamer(&robot.session);
        QSignalSpy failed(&streamer, &JobStreamer::failed);
        QSignalSpy done(&streamer, &JobStreamer::finished);
        const Result r = streamer.runFile(path);
        QVERIFY2(r, qPrintable(r.message()));
        QTRY_VERIFY_WITH_TIMEOUT(failed.count() + done.count() > 0, 20000);
        QCOMPARE(done.count(), 0);
        const QString why = failed.at(0).at(0).toString();
        QVERIFY2(why.startsWith(QLatin1String("line 2: the firmware refused it: not homed")), qPrintable(why));
        QVERIFY2(robot.session.protocol()->stats().linesSent >= quint64(kStartup.size() + 4),
                 "the lines behind the refused one were not in flight: the test proves nothing");
        QTRY_VERIFY_WITH_TIMEOUT(robot.session.protocol()->isIdle(), 5000);
        const QStringList ran = kStartup + kJobStart + QStringList({job[0], QStringLiteral("M1107 S0")});
        QTRY_COMPARE_WITH_TIMEOUT(withoutJobCount(robot.sim.executedLines()), ran, 5000);
        // Halt off again: the next command runs.
        QVERIFY(robot.session.gripper(90));
        QTRY_COMPARE_WITH_TIMEOUT(withoutJobCount(robot.sim.executedLines()).size(), kStartup.size() + 4, 5000);
    }

    void arcsStreamAsChords() {
        // G2/G3 go on the wire as core's parser's chords (relative G1 moves between G91 and G90);
        // a source line counts as done with its last chord, and the effector ends on the arc's end.
        SimSession robot;
        QString error;
        QVERIFY2(robot.start(kFastInstant, &error), qPrintable(error));
        const double z = homePositionMm(RobotProfile::thesisPrototype()).z() - 80;
        const QStringList job{QStringLiteral("G28"), QStringLiteral("G1 X20 Y0 Z%1 F3000").arg(z, 0, 'f', 3),
                              QStringLiteral("G3 X-20 Y0 I-20 J0 F1200 ; half circle, centre at the origin"),
                              QStringLiteral("G2 X0 Y20 R20"), QStringLiteral("G1 X0 Y0")};
        QTemporaryDir dir;
        const QString path =
            writeFile(dir, QStringLiteral("arcs.gcode"), job.join(QLatin1Char('\n')).toLatin1() + "\n");
        JobStreamer streamer(&robot.session);
        QSignalSpy done(&streamer, &JobStreamer::finished);
        QSignalSpy failed(&streamer, &JobStreamer::failed);
        QList<JobProgress> progress;
        connect(&streamer, &JobStreamer::progressed, this, [&](const JobProgress& p) { progress << p; });
        const Result r = streamer.runFile(path);
        QVERIFY2(r, qPrintable(r.message()));
        QVERIFY(streamer.lastCheck().commands > quint64(job.size() + 4));
        QTRY_VERIFY_WITH_TIMEOUT(done.count() + failed.count() > 0, 60000);
        QVERIFY2(failed.isEmpty(), qPrintable(streamer.failure()));
        QCOMPARE(streamer.progress().commandsDone, streamer.lastCheck().commands);

        QTRY_VERIFY_WITH_TIMEOUT(withoutJobCount(robot.sim.executedLines()).endsWith(QStringLiteral("M1107 S0")), 5000);
        const QStringList log = withoutJobCount(robot.sim.executedLines()).mid(kStartup.size() + kJobStart.size());
        QCOMPARE(log.mid(0, 2), job.mid(0, 2));
        QCOMPARE(log.at(2), QStringLiteral("G91"));
        const int g90 = int(log.indexOf(QStringLiteral("G90")));
        QVERIFY(g90 > 4);
        for (int i = 3; i < g90; ++i)
            QVERIFY2(log.at(i).startsWith(QLatin1String("G1 ")), qPrintable(log.at(i)));
        QCOMPARE(log.at(g90 + 1), QStringLiteral("G91"));
        const QStringList tail({job[4], QStringLiteral("M400"), QStringLiteral("M1107 S0")});
        QCOMPARE(log.mid(log.size() - 3), tail);
        QCOMPARE(quint64(log.size() - 2), streamer.lastCheck().commands); // the job's commands plus M400, M1107 S0

        // Line accounting: line 3 (the first arc) is done only when its last chord is.
        const quint64 firstArcCommands = quint64(g90 - 2 + 1); // G91, chords, G90
        for (const JobProgress& p : progress) {
            if (p.commandsDone < 2 + firstArcCommands)
                QVERIFY2(p.linesDone <= 2,
                         qPrintable(QStringLiteral("%1 commands, line %2").arg(p.commandsDone).arg(p.linesDone)));
            else if (p.commandsDone == 2 + firstArcCommands)
                QCOMPARE(p.linesDone, quint64(3));
        }
        // The chords add up to each arc's end exactly (to the 4 decimals on the wire).
        auto sum = [&](int from, int to) {
            double x = 0, y = 0, zz = 0;
            for (int i = from; i < to; ++i) {
                for (const QString& word : log.at(i).split(QLatin1Char(' '))) {
                    if (word.startsWith(QLatin1Char('X')))
                        x += word.mid(1).toDouble();
                    else if (word.startsWith(QLatin1Char('Y')))
                        y += word.mid(1).toDouble();
                    else if (word.startsWith(QLatin1Char('Z')))
                        zz += word.mid(1).toDouble();
                }
            }
            return Eigen::Vector3d(x, y, zz);
        };
        const Eigen::Vector3d first = sum(3, g90), second = sum(g90 + 2, int(log.lastIndexOf(QStringLiteral("G90"))));
        QVERIFY2((first - Eigen::Vector3d(-40, 0, 0)).norm() < 1e-6,
                 qPrintable(QStringLiteral("%1 %2").arg(first.x()).arg(first.y())));
        QVERIFY2((second - Eigen::Vector3d(20, 20, 0)).norm() < 1e-6,
                 qPrintable(QStringLiteral("%1 %2").arg(second.x()).arg(second.y())));
        // G90 was restored: the last (absolute) move took the effector back to (0, 0).
        QVERIFY(robot.session.requestPosition());
        QTRY_VERIFY_WITH_TIMEOUT(robot.session.protocol()->isIdle(), 5000);
        QVERIFY2(
            std::abs(robot.session.position().xMm) < 0.01 && std::abs(robot.session.position().yMm) < 0.01,
            qPrintable(QStringLiteral("%1 %2").arg(robot.session.position().xMm).arg(robot.session.position().yMm)));
    }

    void asynchronousCheckKeepsTheEventLoopRunning() {
        // start(): the check of a 300,000-line file runs on a worker thread; the event loop keeps
        // turning meanwhile, the check reports progress, the bad line comes back in refused().
        SimSession robot;
        QString error;
        QVERIFY2(robot.start(kFastInstant, &error), qPrintable(error));
        const auto sentBefore = robot.session.protocol()->stats().linesSent;
        QStringList big = circleJob(300000);
        big[299990] = QStringLiteral("G1 X400 Y0 F6000");
        QTemporaryDir dir;
        const QString path = writeFile(dir, QStringLiteral("big.gcode"), big.join(QLatin1Char('\n')).toLatin1() + "\n");
        big.clear();
        JobStreamer streamer(&robot.session);
        QSignalSpy refused(&streamer, &JobStreamer::refused);
        QSignalSpy progress(&streamer, &JobStreamer::checkProgress);
        int ticks = 0;
        QTimer timer;
        connect(&timer, &QTimer::timeout, this, [&] { ++ticks; });
        timer.start(10);
        QElapsedTimer t;
        t.start();
        const Result r = streamer.startFile(path);
        QVERIFY2(r, qPrintable(r.message()));
        QVERIFY2(t.elapsed() < 200, "start() blocked");
        QCOMPARE(streamer.state(), JobStreamer::State::Checking);
        QTRY_COMPARE_WITH_TIMEOUT(refused.count(), 1, 120000);
        const double s = t.elapsed() / 1000.0;
        qInfo("checked 300000 lines in %.2f s; the event loop turned %d times meanwhile, %d progress reports", s, ticks,
              int(progress.count()));
        QVERIFY2(ticks >= 3 && progress.count() >= 1,
                 qPrintable(QStringLiteral("%1 ticks, %2 reports").arg(ticks).arg(progress.count())));
        const JobCheck check = refused.at(0).at(0).value<JobCheck>();
        QCOMPARE(check.problemCount, quint64(1));
        QCOMPARE(check.problems.at(0).line, quint64(299991));
        QCOMPARE(streamer.state(), JobStreamer::State::Idle);
        QCOMPARE(robot.session.protocol()->stats().linesSent, sentBefore);

        // Aborted while checking: nothing sent; a good job then runs through start().
        QSignalSpy aborted(&streamer, &JobStreamer::aborted);
        QVERIFY(streamer.startFile(path));
        QVERIFY(streamer.abort());
        QCOMPARE(aborted.count(), 1);
        QTest::qWait(200);
        QCOMPARE(refused.count(), 1);
        QCOMPARE(robot.session.protocol()->stats().linesSent, sentBefore);
        const QStringList job = circleJob(50);
        QSignalSpy done(&streamer, &JobStreamer::finished);
        QVERIFY(streamer.start(JobSource::fromText(job.join(QLatin1Char('\n')).toLatin1(), QStringLiteral("small"))));
        QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 60000);
        QTRY_COMPARE_WITH_TIMEOUT(withoutJobCount(robot.sim.executedLines()), kStartup + kJobStart + job + kJobEnd,
                                  5000);
    }

    void unreachablePointIsRefusedBeforeSending() {
        SimSession robot;
        QString error;
        QVERIFY2(robot.start(kFastInstant, &error), qPrintable(error));
        const auto sentBefore = robot.session.protocol()->stats().linesSent;
        QStringList job = circleJob(20);
        job[7] = QStringLiteral("G1 X400 Y0 F6000");
        job[15] = QStringLiteral("G1 X0 Y0 Z-20 F6000");
        job[16] = QStringLiteral("G1 Z%1").arg(homePositionMm(RobotProfile::thesisPrototype()).z() - 80, 0, 'f', 3);
        QTemporaryDir dir;
        const QString path = writeFile(dir, QStringLiteral("bad.gcode"), job.join(QLatin1Char('\n')).toLatin1());
        JobStreamer streamer(&robot.session);
        const Result r = streamer.runFile(path);
        QVERIFY(!r);
        const JobCheck& c = streamer.lastCheck();
        QCOMPARE(c.problemCount, quint64(2));
        QCOMPARE(c.problems[0].line, quint64(8));
        QCOMPARE(c.problems[1].line, quint64(16));
        QVERIFY2(r.message().contains(QLatin1String("line 8:")) && r.message().contains(QLatin1String("X400")),
                 qPrintable(r.message()));
        QVERIFY2(c.problems[0].reason.contains(QLatin1String("workspace")), qPrintable(c.problems[0].reason));
        QCOMPARE(robot.session.protocol()->stats().linesSent, sentBefore);
        QCOMPARE(robot.session.state(), RobotState::Idle);
        QCOMPARE(withoutJobCount(robot.sim.executedLines()), kStartup);
    }

    void binaryOrGarbageFileIsRefusedClearly() {
        SimSession robot;
        QString error;
        QVERIFY2(robot.start(kFastInstant, &error), qPrintable(error));
        QTemporaryDir dir;
        QByteArray binary;
        for (int i = 0; i < 4096; ++i)
            binary += char((i * 7919) & 0xFF);
        JobStreamer streamer(&robot.session);
        Result r = streamer.runFile(writeFile(dir, QStringLiteral("image.png"), binary));
        QVERIFY(!r);
        QVERIFY2(r.message().contains(QLatin1String("not a G-code text file")), qPrintable(r.message()));
        r = streamer.runFile(writeFile(dir, QStringLiteral("notes.txt"), "hello world\nthis is not g-code\n"));
        QVERIFY(!r);
        QVERIFY2(r.message().contains(QLatin1String("line 1:")) && r.message().contains(QLatin1String("line 2:")),
                 qPrintable(r.message()));
        r = streamer.runFile(dir.filePath(QStringLiteral("missing.gcode")));
        QVERIFY(!r);
        QVERIFY2(r.message().contains(QLatin1String("cannot open")), qPrintable(r.message()));
        QCOMPARE(withoutJobCount(robot.sim.executedLines()), kStartup);
    }
};

QTEST_GUILESS_MAIN(TstStreaming)
#include "tst_streaming.moc"
