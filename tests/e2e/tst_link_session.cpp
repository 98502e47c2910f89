// End-to-end: what a session leaves in the firmware when it ends (plain framing, no auto-report, no halt on refusal),
// checked with a plain sender on deltasim's pty; a killed `deltactl run`, or one cut off by an unplugged or silent
// link, resumed with --resume runs every job line once.
#include "circle_job.h"
#include "deltactl_process.h"
#include "pty_fault_proxy.h"
#include "sim_session.h"

#include "device/frame.h"
#include "device/job_streamer.h"
#include "device/robot_session.h"

#include <QElapsedTimer>
#include <QFile>
#include <QProcess>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QTest>

#include <cmath>
#include <functional>

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

using namespace delta;
using namespace delta::device;

namespace {

// A plain sender (what socat or Printrun does): raw pty, bare lines, reads whole lines.
class PlainSender {
public:
    explicit PlainSender(const QString& path) {
        fd_ = ::open(path.toLocal8Bit().constData(), O_RDWR | O_NOCTTY | O_NONBLOCK);
        if (fd_ >= 0) {
            termios t{};
            tcgetattr(fd_, &t);
            cfmakeraw(&t);
            tcsetattr(fd_, TCSANOW, &t);
        }
    }
    ~PlainSender() {
        if (fd_ >= 0)
            ::close(fd_);
    }
    bool isOpen() const { return fd_ >= 0; }
    void write(const QByteArray& bytes) { (void)!::write(fd_, bytes.constData(), std::size_t(bytes.size())); }
    // Every line read within `ms`.
    QStringList read(int ms) {
        QElapsedTimer t;
        t.start();
        QStringList lines;
        while (t.elapsed() < ms) {
            char buf[512];
            const ssize_t n = ::read(fd_, buf, sizeof buf);
            if (n > 0) {
                for (ssize_t i = 0; i < n; ++i) {
                    if (buf[i] == '\n') {
                        lines << QString::fromLatin1(partial_).trimmed();
                        partial_.clear();
                    } else {
                        partial_ += buf[i];
                    }
                }
            } else {
                QTest::qWait(10);
            }
        }
        return lines;
    }

private:
    int fd_ = -1;
    QByteArray partial_;
};

// The lines of the executed-line log that are job lines (the job has only G-codes; the sessions
// add M-codes of their own).
QStringList jobLinesOf(const QStringList& log) {
    QStringList out;
    for (const QString& l : log)
        if (l.startsWith(QLatin1Char('G')))
            out << l;
    return out;
}

double envNumber(const char* name, double fallback) {
    bool ok = false;
    const double v = qEnvironmentVariable(name).toDouble(&ok);
    return ok ? v : fallback;
}

} // namespace

class TstLinkSession : public QObject {
    Q_OBJECT
private slots:
    void endingASessionLeavesThePlainFirmware() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--instant")}, &error), qPrintable(error));
        {
            RobotSession session(RobotProfile::thesisPrototype());
            QVERIFY(connectSession(session, sim.linkPath()));
            QVERIFY(session.protocol()->crcActive());
            QVERIFY(session.firmware().autoreportPos && session.firmware().haltOnRefusal);
            QTRY_VERIFY_WITH_TIMEOUT(session.protocol()->isIdle(), 5000);
            QVERIFY(session.sendTracked(QStringLiteral("M1107 S1")) != 0); // as a job arms it
            const Result r = session.disconnectFromRobot();
            QVERIFY2(r, qPrintable(r.message()));
            QCOMPARE(r.message(), QStringLiteral("firmware restored: M1108 S0, M1107 S0, M154 S0, M1100 S0"));
            QCOMPARE(session.state(), RobotState::Disconnected);
        }
        const QStringList ran = sim.executedLines();
        QVERIFY2(ran.endsWith(QStringLiteral("M1100 S0")), qPrintable(ran.join(QLatin1Char('|'))));

        // A plain sender now: bare lines run, replies have no CRC, no position reports arrive
        // unasked (M154 was 1 s), and a refused line does not halt the next one (M1107 off).
        PlainSender plain(sim.linkPath());
        QVERIFY(plain.isOpen());
        plain.read(300); // anything still on the wire from the session
        plain.write("M114\nG1 X0 Y0 Z50\nM280 P0 S45\n");
        const QStringList lines = plain.read(2500);
        const QString all = lines.join(QLatin1Char('|'));
        QCOMPARE(lines.filter(QRegularExpression(QStringLiteral("^ok N\\d+ P\\d+ B\\d+$"))).size(), 3);
        QCOMPARE(lines.filter(QStringLiteral("X:")).size(), 1);
        QVERIFY2(!all.contains(QLatin1Char('^')) && !all.contains(QLatin1String("CRC framing")), qPrintable(all));
        QVERIFY2(lines.contains(QStringLiteral("Error:not homed: send G28")), qPrintable(all));
        QTRY_VERIFY_WITH_TIMEOUT(sim.executedLines().endsWith(QStringLiteral("M280 P0 S45")), 3000);
    }

    // A job through a noisy link from the first byte (bytes flipped both ways, some dropped, the
    // link unplugged twice): every run either runs every job line exactly once in CRC framing, or
    // stops at the handshake saying CRC framing could not be had. ctest runs 2 seeds of a
    // 1,000-line job; tools/link-fault-bench (docs/performance.md) the 10,000-line job on 20 seeds through
    // DELTA_LINK_SEEDS, DELTA_LINK_LINES, DELTA_LINK_CORRUPT, DELTA_LINK_DROP, DELTA_LINK_UNPLUGS,
    // DELTA_LINK_ONEWAY (faults towards the firmware only). One "LINK ..." line per run.
    void noisyLinkRunsTheJobExactly_data() {
        QTest::addColumn<quint32>("seed");
        const int seeds = int(envNumber("DELTA_LINK_SEEDS", 2));
        const int first = int(envNumber("DELTA_LINK_SEED0", 1));
        for (int i = 0; i < seeds; ++i)
            QTest::newRow(qPrintable(QStringLiteral("seed %1").arg(first + i))) << quint32(first + i);
    }
    void noisyLinkRunsTheJobExactly() {
        QFETCH(quint32, seed);
        const int lines = int(envNumber("DELTA_LINK_LINES", 1000));
        const double corrupt = envNumber("DELTA_LINK_CORRUPT", 0.01), drop = envNumber("DELTA_LINK_DROP", 0.001);
        const int unplugs = int(envNumber("DELTA_LINK_UNPLUGS", 2));
        const bool oneWay = envNumber("DELTA_LINK_ONEWAY", 0) != 0;
        const int baud = int(envNumber("DELTA_LINK_BAUD", 0)); // 0: the pty unpaced
        DeltasimProcess sim;
        QString error;
        QStringList simArgs{QStringLiteral("--instant")};
        if (baud > 0)
            simArgs << QStringLiteral("--baud") << QString::number(baud);
        QVERIFY2(sim.start(simArgs, &error), qPrintable(error));
        QTemporaryDir dir;
        const QString link = dir.filePath(QStringLiteral("deltasim-proxy"));
        PtyFaultProxy proxy(sim.ptyPath(), link, seed);
        PtyFaultProxy::Faults faults{corrupt, drop};
        faults.towardsClient = !oneWay;
        proxy.setFaults(faults); // from the first byte: the handshake too
        QVERIFY2(proxy.start(&error), qPrintable(error));

        RobotSession session(RobotProfile::thesisPrototype());
        if (qEnvironmentVariableIsSet("DELTA_E2E_TRACE"))
            connect(&session, &RobotSession::consoleLine, this,
                    [](bool out, const QString& t) { qInfo("%s %s", out ? ">" : "<", qPrintable(t)); });
        LineProtocol::Options o;
        o.handshakeTimeoutMs = 10000;
        session.setProtocolOptions(o);
        session.setAutoReconnect(10000, 100);
        QElapsedTimer clock;
        clock.start();
        QSignalSpy up(&session, &RobotSession::connected);
        QSignalSpy refused(&session, &RobotSession::connectionFailed);
        QVERIFY(session.connectTo(link));
        QTRY_VERIFY_WITH_TIMEOUT(up.count() + refused.count() > 0, 15000);
        const double handshakeS = clock.elapsed() / 1000.0;
        if (!refused.isEmpty()) {
            // The allowed other outcome: stopped, saying why, nothing of the job sent.
            const QString why = refused.at(0).at(0).toString();
            qInfo("LINK seed=%u lines=%d corrupt=%g drop=%g oneway=%d outcome=stopped handshake_s=%.2f why=\"%s\"",
                  seed, lines, corrupt, drop, int(oneWay), handshakeS, qPrintable(why));
            QVERIFY2(why.contains(QLatin1String("CRC framing could not be negotiated")), qPrintable(why));
            return;
        }
        QVERIFY(session.protocol()->crcActive());
        QTRY_VERIFY_WITH_TIMEOUT(session.protocol()->isIdle() || session.state() == RobotState::Disconnected, 20000);
        QCOMPARE(session.state(), RobotState::Idle);

        const QStringList job = circleJob(lines - 1);
        const QString path = dir.filePath(QStringLiteral("job.gcode"));
        {
            QFile f(path);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write(job.join(QLatin1Char('\n')).toLatin1() + "\n");
        }
        std::size_t jobWireBytes = 0;
        for (int i = 0; i < job.size(); ++i)
            jobWireBytes += frameCrc(10 + i, job[i].toStdString()).size();
        const auto before = session.protocol()->stats();
        JobStreamer streamer(&session);
        int unplugged = 0;
        connect(&streamer, &JobStreamer::progressed, this, [&](const JobProgress& p) {
            if (unplugged < unplugs &&
                p.commandsDone >= quint64(job.size()) * quint64(unplugged + 1) / quint64(unplugs + 1)) {
                ++unplugged;
                proxy.bounce(300);
            }
        });
        clock.restart();
        const Result r = streamer.runFile(path);
        QVERIFY2(r, qPrintable(r.message()));
        // No hang: the run ends, or makes progress at least every 30 s.
        QElapsedTimer still;
        still.start();
        quint64 lastDone = 0;
        while (streamer.state() == JobStreamer::State::Streaming || streamer.state() == JobStreamer::State::Finishing ||
               streamer.state() == JobStreamer::State::Paused) {
            QTest::qWait(50);
            if (streamer.progress().commandsDone != lastDone) {
                lastDone = streamer.progress().commandsDone;
                still.restart();
            }
            QVERIFY2(
                still.elapsed() < 30000,
                qPrintable(QStringLiteral("no progress for 30 s at %1 of %2 commands").arg(lastDone).arg(job.size())));
        }
        const double jobS = clock.elapsed() / 1000.0;
        QVERIFY2(streamer.state() == JobStreamer::State::Done, qPrintable(streamer.failure()));
        QVERIFY(session.protocol()->crcActive());
        const auto& st = session.protocol()->stats();
        qInfo(
            "LINK seed=%u lines=%d baud=%d corrupt=%g drop=%g oneway=%d unplugs=%d outcome=ok handshake_s=%.2f "
            "job_s=%.1f "
            "lines_per_s=%.0f bytes_ratio=%.2f resend_requests=%llu timeouts=%llu resyncs=%llu handshake_retries=%llu "
            "dropped_replies=%llu corrupted=%d dropped=%d",
            seed, lines, baud, corrupt, drop, int(oneWay), unplugged, handshakeS, jobS, job.size() / jobS,
            double(st.bytesWritten - before.bytesWritten) / double(jobWireBytes),
            (unsigned long long)(st.resendRequests - before.resendRequests),
            (unsigned long long)(st.timeouts - before.timeouts), (unsigned long long)st.framingResyncs,
            (unsigned long long)st.handshakeRetries, (unsigned long long)st.droppedReplies, proxy.corrupted,
            proxy.dropped);
        QCOMPARE(unplugged, unplugs);
        QTRY_COMPARE_WITH_TIMEOUT(jobLinesOf(sim.executedLines()).size(), job.size(), 5000);
        QCOMPARE(jobLinesOf(sim.executedLines()), job);
    }

    void killedRunResumesExactly() {
#ifndef DELTACTL_PATH
        QSKIP("deltactl is not built");
#else
        // deltactl killed (SIGKILL: no restore, the firmware left in CRC framing with a job's lines
        // in its buffers) in the middle of a 3000-line job; then `run --resume`: the firmware's job
        // line count says what ran, and the executed-line log holds every job line once.
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--instant")}, &error), qPrintable(error));
        QTemporaryDir dir;
        const QStringList job = circleJob(2999);
        const QString path = dir.filePath(QStringLiteral("job.gcode"));
        {
            QFile f(path);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write(job.join(QLatin1Char('\n')).toLatin1() + "\n");
        }
        const QString state = dir.filePath(QStringLiteral("state"));
        const QStringList port{QStringLiteral("--port"), sim.linkPath()};
        {
            DeltactlProcess first(state);
            first.start(QStringList{QStringLiteral("run"), path} + port);
            QVERIFY(first.process.waitForStarted(5000));
            QTRY_VERIFY_WITH_TIMEOUT(jobLinesOf(sim.executedLines()).size() >= 1000, 60000);
            first.process.kill();
            QVERIFY(first.process.waitForFinished(5000));
        }
        const int ranBefore = int(jobLinesOf(sim.executedLines()).size());
        QVERIFY2(ranBefore < job.size() - 100, "the job ended before the kill: the test proves nothing");
        QVERIFY(QFile::exists(state + QStringLiteral("/deltastudio/jobs")));

        // A plain run of the same file is refused while the interrupted one is recorded.
        DeltactlProcess plain(state);
        QCOMPARE(plain.run(QStringList{QStringLiteral("run"), path} + port, 30000), 5);
        const QString refusal = plain.output();
        QVERIFY2(refusal.contains(QLatin1String("--resume")) && refusal.contains(QLatin1String("nothing sent")),
                 qPrintable(refusal));

        DeltactlProcess resume(state);
        const int code =
            resume.run(QStringList{QStringLiteral("run"), QStringLiteral("--resume"), path} + port, 120000);
        const QString said = resume.output();
        QVERIFY2(code == 0, qPrintable(QStringLiteral("exit %1: %2").arg(code).arg(said)));
        QVERIFY2(said.contains(QLatin1String("resuming")), qPrintable(said));
        QTRY_COMPARE_WITH_TIMEOUT(jobLinesOf(sim.executedLines()).size(), job.size(), 5000);
        QCOMPARE(jobLinesOf(sim.executedLines()), job);
        qInfo("killed after %d job lines had run; resumed: %s", ranBefore,
              qPrintable(said.section(QLatin1Char('\n'), 0, 0)));

        // The record is gone with the job done: nothing to resume.
        DeltactlProcess again(state);
        QCOMPARE(again.run(QStringList{QStringLiteral("run"), QStringLiteral("--resume"), path} + port, 30000), 1);
        QVERIFY2(again.output().contains(QLatin1String("no interrupted run")), "resumed a finished job");
#endif
    }

    void linkLostLongerThanTheBridgeResumesExactly() {
        // The link unplugged for 15 s in the middle of a 3000-line job, longer than the 10 s that
        // `deltactl run` bridges: deltactl must see the hang-up, give up and end by itself (bound:
        // the 10 s bridge, the 3 s the restore may take, and 20 s for the load), saying how to
        // continue; then `run --resume` through the same link, back: every job line ran once.
        cutTheLinkThenResume(
            {QStringLiteral("--instant")}, circleJob(2999), 1000, [](PtyFaultProxy& p) { p.bounce(15000); },
            [](PtyFaultProxy&) {}, 15500, 10000 + 3000 + 20000, QStringLiteral("link lost"));
    }

    void silentLinkWithThePlannerFullIsDeclaredLost() {
        // The port stays open and nothing comes any more (a USB-serial adapter whose board lost
        // power) while the firmware's planner is full, so that no ok is due until a planned move
        // ends: real-time motion, 0.63 mm moves at 20 mm/s (31 ms each as planned). The session
        // must declare the link dead once the silence outlasts the reply timeouts (6 x 2.5 s) plus
        // twice the planned time of the lines without their ok (at most 64 lines x 31 ms: 2 s),
        // checked every 2.5 s; after the reopen that finds it silent again, the same once more;
        // then deltactl ends (exit 6): at most 2 x (15 + 4 + 2.5) + 3 (restore) + 20 (load) s.
        // Then the link comes back and `run --resume` runs the rest: every job line ran once.
        const Eigen::Vector3d home = homePositionMm(RobotProfile::thesisPrototype());
        QStringList job{QStringLiteral("G28"), QStringLiteral("G1 X30 Y0 Z%1 F3000").arg(home.z() - 80, 0, 'f', 3)};
        for (int i = 1; i < 300; ++i) {
            const double a = 2 * M_PI * i / 300;
            job << QStringLiteral("G1 X%1 Y%2 F1200").arg(30 * std::cos(a), 0, 'f', 3).arg(30 * std::sin(a), 0, 'f', 3);
        }
        cutTheLinkThenResume(
            {}, job, 30, [](PtyFaultProxy& p) { p.silence(600000); }, [](PtyFaultProxy& p) { p.silence(0); }, 0,
            2 * (15000 + 4000 + 2500) + 3000 + 20000, QStringLiteral("while its planner was full"));
    }

private:
    // Runs `job` with `deltactl run` through a PtyFaultProxy; once `after` job lines ran, `cut`
    // breaks the link: deltactl must end by itself within endMs, with exit 6 (link lost), a
    // message containing `said` and the way to continue; `restore` mends the link (downMs after
    // the cut at the earliest) and `run --resume` must finish the job, every job line run once.
    // Waits pump the event loop (the proxy runs on it): no waitForFinished.
    void cutTheLinkThenResume(const QStringList& simArgs, const QStringList& job, int after,
                              const std::function<void(PtyFaultProxy&)>& cut,
                              const std::function<void(PtyFaultProxy&)>& restore, int downMs, int endMs,
                              const QString& said) {
#ifndef DELTACTL_PATH
        Q_UNUSED(simArgs)
        Q_UNUSED(job)
        Q_UNUSED(after)
        Q_UNUSED(cut)
        Q_UNUSED(restore)
        Q_UNUSED(downMs)
        Q_UNUSED(endMs)
        Q_UNUSED(said)
        QSKIP("deltactl is not built");
#else
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start(simArgs, &error), qPrintable(error));
        QTemporaryDir dir;
        const QString link = dir.filePath(QStringLiteral("deltasim-proxy"));
        PtyFaultProxy proxy(sim.ptyPath(), link, 7);
        QVERIFY2(proxy.start(&error), qPrintable(error));
        const QString path = dir.filePath(QStringLiteral("job.gcode"));
        {
            QFile f(path);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write(job.join(QLatin1Char('\n')).toLatin1() + "\n");
        }
        const QString state = dir.filePath(QStringLiteral("state"));
        const QStringList port{QStringLiteral("--port"), link};
        const auto finish = [](QProcess& p, int ms) {
            QElapsedTimer t;
            t.start();
            while (p.state() != QProcess::NotRunning && t.elapsed() < ms)
                QTest::qWait(20);
            return p.state() == QProcess::NotRunning;
        };
        DeltactlProcess first(state);
        first.start(QStringList{QStringLiteral("run"), path} + port);
        QVERIFY(first.process.waitForStarted(5000));
        QTRY_VERIFY_WITH_TIMEOUT(jobLinesOf(sim.executedLines()).size() >= after, 60000);
        QElapsedTimer down;
        down.start();
        cut(proxy);
        const bool ended = finish(first.process, endMs);
        const double endedS = down.elapsed() / 1000.0;
        const QString out = first.output();
        if (!ended)
            first.process.kill();
        QVERIFY2(ended, qPrintable(QStringLiteral("deltactl did not end %1 s after the cut: %2").arg(endedS).arg(out)));
        QVERIFY2(first.process.exitCode() == 6,
                 qPrintable(QStringLiteral("exit %1: %2").arg(first.process.exitCode()).arg(out)));
        QVERIFY2(out.contains(said), qPrintable(out));
        QVERIFY2(out.contains(QLatin1String("--resume")), qPrintable(out));
        const int ranBefore = int(jobLinesOf(sim.executedLines()).size());
        QVERIFY2(ranBefore < job.size() - 100, "the job ended before the cut: the test proves nothing");
        while (down.elapsed() < downMs)
            QTest::qWait(50);
        restore(proxy);
        DeltactlProcess resume(state);
        QElapsedTimer clock;
        clock.start();
        resume.start(QStringList{QStringLiteral("run"), QStringLiteral("--resume"), path} + port);
        const bool resumed = finish(resume.process, 120000);
        if (!resumed)
            resume.process.kill();
        const QString again = resume.output();
        QVERIFY2(resumed, qPrintable(QStringLiteral("deltactl --resume did not end within 120 s: %1").arg(again)));
        QVERIFY2(resume.process.exitCode() == 0,
                 qPrintable(QStringLiteral("exit %1: %2").arg(resume.process.exitCode()).arg(again)));
        QTRY_COMPARE_WITH_TIMEOUT(jobLinesOf(sim.executedLines()).size(), job.size(), 5000);
        QCOMPARE(jobLinesOf(sim.executedLines()), job);
        const QStringList lines = out.split(QLatin1Char('\n'), Qt::SkipEmptyParts);
        qInfo("cut after %d job lines had run; deltactl ended %.1f s after (exit 6): %s; resumed in %.1f s: %s",
              ranBefore, endedS, qPrintable(lines.isEmpty() ? QString() : lines.last()), clock.elapsed() / 1000.0,
              qPrintable(again.section(QLatin1Char('\n'), 0, 0)));
#endif
    }
};

QTEST_GUILESS_MAIN(TstLinkSession)
#include "tst_link_session.moc"
