// End-to-end: deltactl's waits end within bounds derived from what they wait for — a job whose
// robot stops finishing commands (held behind deltactl's back, still answering busy), a runner jog
// slower than planned (deltasim at a fifth of real time), a step capture whose samples never come (the
// link silent) — each with a message naming what did not finish, and the stop sent; and the same jog
// at real speed finishes within its bound.
#include "circle_job.h"
#include "deltactl_process.h"
#include "deltasim_process.h"
#include "pty_fault_proxy.h"

#include "core/portable/protocol.h"

#include <QElapsedTimer>
#include <QFile>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QProcess>
#include <QTemporaryDir>
#include <QTest>

#include <cmath>
#include <memory>
#include <optional>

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

// deltasim behind a fault proxy (the link deltactl opens), with a folder for the job and deltactl's state.
// Declared in this order, the proxy closes before the folder goes and deltasim stops last.
struct ProxiedSim {
    DeltasimProcess sim;
    QTemporaryDir dir;
    std::unique_ptr<PtyFaultProxy> proxy;
    QString link;

    bool start(quint32 seed, QString* error) {
        if (!sim.start({}, error))
            return false;
        link = dir.filePath(QStringLiteral("deltasim-proxy"));
        proxy = std::make_unique<PtyFaultProxy>(sim.ptyPath(), link, seed);
        return proxy->start(error);
    }
};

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
        ProxiedSim p;
        QString error;
        QVERIFY2(p.start(3, &error), qPrintable(error));
        const QStringList job = circleJob(2999);
        const QString path = p.dir.filePath(QStringLiteral("job.gcode"));
        {
            QFile f(path);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write(job.join(QLatin1Char('\n')).toLatin1() + "\n");
        }
        DeltactlProcess run(p.dir.filePath(QStringLiteral("state")));
        run.start({QStringLiteral("run"), path, QStringLiteral("--port"), p.link});
        QVERIFY(run.process.waitForStarted(5000));
        QTRY_VERIFY_WITH_TIMEOUT(jobLinesOf(p.sim.executedLines()).size() >= 300, 120000);
        QElapsedTimer held;
        held.start();
        p.proxy->inject(QByteArray(1, char(delta::portable::protocol::kFeedHoldByte)));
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
        const qsizetype ran = jobLinesOf(p.sim.executedLines()).size();
        QVERIFY(ran < job.size());
        QTest::qWait(1500);
        QCOMPARE(jobLinesOf(p.sim.executedLines()).size(), ran);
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
        // deltactl stopped the runner (jog cancel) and says so: it is short of the 10 mm and stays
        // where it is (unstopped, it would still run at 1 mm/s of simulated time for ~20 s).
        QVERIFY2(out.contains(QLatin1String("; stopped it (jog cancel); position unknown (not homed), counts A ")),
                 qPrintable(out));
        const auto countsA = [&sim] {
            DeltactlProcess status(sim.dirPath());
            status.start(
                {QStringLiteral("status"), QStringLiteral("--json"), QStringLiteral("--port"), sim.linkPath()});
            if (!status.finish(30000) || status.process.exitCode() != 0)
                return std::optional<qint64>();
            const QJsonObject pos =
                QJsonDocument::fromJson(status.process.readAllStandardOutput()).object()["position"].toObject();
            return std::optional<qint64>(pos["counts"].toArray().at(0).toInteger());
        };
        const std::optional<qint64> first = countsA();
        QTest::qWait(3000); // 0.6 s of simulated time: 0.6 mm, ~37 counts at 1 mm/s
        const std::optional<qint64> second = countsA();
        QVERIFY(first && second);
        const double mmPerCount = 163.0 / 10000.0; // the profile's counts per mm (thesis eq. 6.1)
        QVERIFY2(std::abs(*second - *first) <= 2 && std::abs(*first) * mmPerCount < 9.5,
                 qPrintable(QStringLiteral("counts A %1, then %2").arg(*first).arg(*second)));
        qInfo("deltactl ended after %.1f s: %s; runner A stayed at %lld counts", s, qPrintable(out.trimmed()),
              qlonglong(*second));
#endif
    }

    void pidStepWhoseSamplesDoNotComeEndsWithinItsBound() {
#ifndef DELTACTL_PATH
        QSKIP("deltactl is not built");
#else
        // A 500 ms step capture: bound its 500 ms, 1.7 s for its 500 samples on the wire and 10 s,
        // 12.2 s. Once the firmware runs M1101 the link goes silent both ways (a proxy between
        // them drops every byte): the samples never come. deltactl must end at the bound (exit 1)
        // naming the capture, before the link's own 15 s without a readable line, send the stop and
        // say that the robot did not confirm it; no file. Homing first in real time (M1101 needs it).
        ProxiedSim p;
        QString error;
        QVERIFY2(p.start(5, &error), qPrintable(error));
        DeltactlProcess home(p.dir.filePath(QStringLiteral("state")));
        home.start({QStringLiteral("home"), QStringLiteral("--port"), p.link});
        QVERIFY2(home.finish(150000) && home.process.exitCode() == 0, qPrintable(home.output()));
        const QString csv = p.dir.filePath(QStringLiteral("step.csv"));
        DeltactlProcess step(p.dir.filePath(QStringLiteral("state")));
        QElapsedTimer t;
        t.start();
        step.start({QStringLiteral("pid"), QStringLiteral("step"), QStringLiteral("0"), QStringLiteral("200"),
                    QStringLiteral("500"), QStringLiteral("--out"), csv, QStringLiteral("--port"), p.link});
        QTRY_VERIFY_WITH_TIMEOUT(p.sim.executedLines().contains(QStringLiteral("M1101 C0 S200 T500 R1")), 20000);
        p.proxy->silence(60000);
        const bool ended = step.finish(12200 + 30000);
        const double s = t.elapsed() / 1000.0;
        const QString out = step.output();
        if (!ended)
            step.process.kill();
        QVERIFY2(ended, qPrintable(QStringLiteral("deltactl pid step did not end within %1 s: %2").arg(s).arg(out)));
        QVERIFY2(step.process.exitCode() == 1,
                 qPrintable(QStringLiteral("exit %1: %2").arg(step.process.exitCode()).arg(out)));
        QVERIFY2(out.contains(QLatin1String("deltactl pid: the step capture of column 0 did not end within 12.2 s "
                                            "(its 500 ms, 1.7 s for its samples on the wire and 10 s); sent the stop "
                                            "(jog cancel), but ")),
                 qPrintable(out));
        QVERIFY2(s >= 12.2, qPrintable(QStringLiteral("ended after %1 s: %2").arg(s).arg(out)));
        QVERIFY(!QFile::exists(csv));
        QVERIFY(!QFile::exists(csv + QStringLiteral(".tmp")));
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
