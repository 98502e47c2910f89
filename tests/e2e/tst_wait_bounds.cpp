// End-to-end: deltactl's waits end within bounds derived from what they wait for — a job whose
// robot stops finishing commands (held behind deltactl's back, still answering busy), a runner jog
// slower than planned (deltasim at a fifth of real time) — each with a message naming what did not
// finish; and the same jog at real speed finishes within its bound.
#include "circle_job.h"
#include "deltactl_process.h"
#include "deltasim_process.h"
#include "pty_fault_proxy.h"

#include "core/portable/protocol.h"

#include <QElapsedTimer>
#include <QFile>
#include <QProcess>
#include <QTemporaryDir>
#include <QTest>

namespace {

// The lines of the executed-line log that are job lines (the job has only G-codes; the session's
// own lines are M-codes).
QStringList jobLinesOf(const QStringList& executed) {
    QStringList out;
    for (const QString& l : executed)
        if (l.startsWith(QLatin1Char('G')))
            out << l;
    return out;
}

// deltactl jog of runner 0 by -10 mm at 1 mm/s on `sim`.
QStringList jogRunner0(const DeltasimProcess& sim) {
    return {QStringLiteral("jog"),    QStringLiteral("--runner"), QStringLiteral("0"),      QStringLiteral("-10"),
            QStringLiteral("--feed"), QStringLiteral("1"),        QStringLiteral("--port"), sim.linkPath()};
}

} // namespace

class TstWaitBounds : public QObject {
    Q_OBJECT
private slots:
    void jobWhoseRobotStopsFinishingEndsWithinItsBound() {
#ifndef DELTACTL_PATH
        QSKIP("deltactl is not built");
#else
        // A hold byte reaches the firmware behind deltactl's back (deltactl did not ask for it,
        // so its job is still streaming): the robot stops, the firmware answers busy every 2 s and
        // finishes nothing. deltactl must give up once no command finished for longer than its
        // commands in flight and the moves planned may take (6 x 2.5 s and twice their planned
        // time: short moves, at most 64 x 6 ms), checked every second, stop the robot and end
        // (exit 1): bound 15 + 1 + 1 + 3 (restore) + 20 (load) s.
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({}, &error), qPrintable(error));
        QTemporaryDir dir;
        const QString link = dir.filePath(QStringLiteral("deltasim-proxy"));
        PtyFaultProxy proxy(sim.ptyPath(), link, 3);
        QVERIFY2(proxy.start(&error), qPrintable(error));
        const QStringList job = circleJob(2999);
        const QString path = dir.filePath(QStringLiteral("job.gcode"));
        {
            QFile f(path);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write(job.join(QLatin1Char('\n')).toLatin1() + "\n");
        }
        DeltactlProcess run(dir.filePath(QStringLiteral("state")));
        run.start({QStringLiteral("run"), path, QStringLiteral("--port"), link});
        QVERIFY(run.process.waitForStarted(5000));
        QTRY_VERIFY_WITH_TIMEOUT(jobLinesOf(sim.executedLines()).size() >= 300, 120000);
        QElapsedTimer held;
        held.start();
        proxy.inject(QByteArray(1, char(delta::portable::protocol::kFeedHoldByte)));
        const bool ended = run.finish(15000 + 1000 + 1000 + 3000 + 20000);
        const double endedS = held.elapsed() / 1000.0;
        const QString out = run.output();
        if (!ended)
            run.process.kill();
        QVERIFY2(ended,
                 qPrintable(QStringLiteral("deltactl did not end %1 s after the hold: %2").arg(endedS).arg(out)));
        QVERIFY2(run.process.exitCode() == 1,
                 qPrintable(QStringLiteral("exit %1: %2").arg(run.process.exitCode()).arg(out)));
        QVERIFY2(out.contains(QLatin1String("no command of the job finished for")) &&
                     out.contains(QLatin1String("the robot did not finish what follows source line")) &&
                     out.contains(QLatin1String("--resume")),
                 qPrintable(out));
        // Not before the bound: at least the reply timeouts passed since the hold.
        QVERIFY2(endedS >= 15.0, qPrintable(QStringLiteral("ended after %1 s: %2").arg(endedS).arg(out)));
        // Stopped: nothing of the job runs any more.
        const qsizetype ran = jobLinesOf(sim.executedLines()).size();
        QVERIFY(ran < job.size());
        QTest::qWait(1500);
        QCOMPARE(jobLinesOf(sim.executedLines()).size(), ran);
        qInfo("held after %lld job lines; deltactl ended %.1f s after (exit 1): %s", qlonglong(ran), endedS,
              qPrintable(out.trimmed().section(QLatin1Char('\n'), -1)));
#endif
    }

    void runnerJogSlowerThanPlannedEndsWithinItsBound() {
#ifndef DELTACTL_PATH
        QSKIP("deltactl is not built");
#else
        // 10 mm at 1 mm/s: planned 10 s, bound twice that and 10 s. deltasim at a fifth of real
        // time takes 50 s of wall time over it (its busy every 10 s keeps the link alive):
        // deltactl must end at the bound (exit 1) naming the jog; not before it.
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--speed"), QStringLiteral("0.2")}, &error), qPrintable(error));
        DeltactlProcess jog(sim.dirPath());
        const auto [ended, s, out] = jog.runPumping(jogRunner0(sim), 30000 + 20000);
        QVERIFY2(ended, qPrintable(QStringLiteral("deltactl jog did not end within %1 s: %2").arg(s).arg(out)));
        QVERIFY2(jog.process.exitCode() == 1,
                 qPrintable(QStringLiteral("exit %1: %2").arg(jog.process.exitCode()).arg(out)));
        QVERIFY2(out.contains(QLatin1String("the jog of runner 0 by -10 mm did not finish within 30")) &&
                     out.contains(QLatin1String("(planned 10")),
                 qPrintable(out));
        QVERIFY2(s >= 30.0, qPrintable(QStringLiteral("ended after %1 s: %2").arg(s).arg(out)));
        qInfo("deltactl ended after %.1f s: %s", s, qPrintable(out.trimmed()));
#endif
    }

    void runnerJogAtRealSpeedFinishesWithinItsBound() {
#ifndef DELTACTL_PATH
        QSKIP("deltactl is not built");
#else
        // The same jog in real time: about 10 s and the ramps, inside its 30 s.
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({}, &error), qPrintable(error));
        DeltactlProcess jog(sim.dirPath());
        const auto [ended, s, out] = jog.runPumping(jogRunner0(sim), 30000 + 20000);
        QVERIFY2(ended, qPrintable(out));
        QVERIFY2(jog.process.exitCode() == 0,
                 qPrintable(QStringLiteral("exit %1: %2").arg(jog.process.exitCode()).arg(out)));
        qInfo("jog finished in %.1f s: %s", s, qPrintable(out.trimmed()));
#endif
    }
};

QTEST_GUILESS_MAIN(TstWaitBounds)
#include "tst_wait_bounds.moc"
