// End-to-end: the job time estimated before a job starts (JobTime with the limits the session read from the firmware)
// against the time the simulated robot took (deltasim's truth log, simulated time), for the two thesis jobs and a 2
// 000-move job, over a real pty.
#include "sim_session.h"

#include "device/job_streamer.h"
#include "device/robot_session.h"

#include <QFile>
#include <QFileInfo>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QTest>

#include <cmath>

using namespace delta;
using namespace delta::device;

namespace {

// deltasim's simulated time runs this many times the wall clock (the plant at 0.1 ms sub-steps
// made about 3.5 on the loaded 2-core machine; a slower machine lets it lag, which changes
// nothing measured here: every time is simulated time).
const QString kSpeed = QStringLiteral("4");

struct Motion {
    double firstS = -1, lastS = -1; // the first and last change of the firmware's commanded point
    double flatS = 0;               // time in stretches of more than 30 ms without a change
};

// The commanded point (the truth log's columns 8-10) over the rows from byte `from` on.
Motion commandedMotion(const QString& truthLog, qint64 from) {
    Motion m;
    QFile f(truthLog);
    if (!f.open(QIODevice::ReadOnly) || !f.seek(from))
        return m;
    QByteArray prev;
    while (!f.atEnd()) {
        const QByteArray row = f.readLine().trimmed();
        const QList<QByteArray> w = row.split(' ');
        if (w.size() < 10 || row.startsWith("byte") || row.startsWith("exec") || row.startsWith("t_s"))
            continue; // t, effector, encoders, commanded point (then what later columns add); not the header
        const double t = w[0].toDouble();
        const QByteArray point = w[7] + ' ' + w[8] + ' ' + w[9];
        if (!prev.isEmpty() && point != prev) {
            if (m.firstS < 0)
                m.firstS = t;
            else if (t - m.lastS > 0.03)
                m.flatS += t - m.lastS;
            m.lastS = t;
        }
        prev = point;
    }
    return m;
}

// The first source line that moves (G0..G3), 1-based.
quint64 firstMoveLine(const QByteArray& job) {
    quint64 n = 0;
    for (const QByteArray& l : job.split('\n')) {
        ++n;
        const QByteArray t = l.trimmed().toUpper();
        if (t.startsWith("G0 ") || t.startsWith("G1 ") || t.startsWith("G2 ") || t.startsWith("G3 "))
            return n;
    }
    return 0;
}

// 2 000 chords of a spiral at Z 60 (radius 8 to 30 mm, 0.015 rad each: 0.12 to 0.45 mm long).
QByteArray spiralJob() {
    QByteArray g = "G21\nG90\nG0 X8 Y0 Z60\n";
    for (int k = 1; k < 2000; ++k) {
        const double a = 0.015 * k, r = 8 + 22.0 * k / 2000;
        g += QStringLiteral("G1 X%1 Y%2 F1200\n")
                 .arg(r * std::cos(a), 0, 'f', 4)
                 .arg(r * std::sin(a), 0, 'f', 4)
                 .toLatin1();
    }
    return g;
}

} // namespace

class TstJobTimeE2e : public QObject {
    Q_OBJECT
private slots:
    void initTestCase() {
        QString error;
        QVERIFY2(robot_.start({QStringLiteral("--speed"), kSpeed}, &error, DeltasimProcess::Logs::ExecutedAndTruth, -1),
                 qPrintable(error));
        QTRY_VERIFY_WITH_TIMEOUT(!robot_.session.machineMotionPending(), 10000);
        QVERIFY2(robot_.session.machineMotion().has_value(), qPrintable(robot_.session.machineMotionUnknown()));
        // Homed before the jobs, so that a job's own G28 starts (and ends) at home: the commanded
        // point does not change during it, and the first change is the job's first move.
        QVERIFY(robot_.session.home());
        QTRY_VERIFY_WITH_TIMEOUT(robot_.session.state() == RobotState::Idle && robot_.session.positionKnown(), 120000);
    }

    void thesisDrawing() { measure(QStringLiteral(DELTA_JOBS_DIR "/thesis-drawing.gcode"), {}, 1); }
    void thesisPickPlace() { measure(QStringLiteral(DELTA_JOBS_DIR "/thesis-pick-place.gcode"), {}, 1); }
    void twoThousandMoves() { measure({}, spiralJob(), 0); }

private:
    QString truthLog() const { return robot_.sim.truthLogPath(); }

    void measure(const QString& file, QByteArray text, quint64 homings) {
        if (!file.isEmpty()) {
            QFile f(file);
            QVERIFY(f.open(QIODevice::ReadOnly));
            text = f.readAll();
        }
        const QString path = dir_.filePath(QStringLiteral("job.gcode"));
        {
            QFile f(path);
            QVERIFY(f.open(QIODevice::WriteOnly | QIODevice::Truncate));
            f.write(text);
        }
        const qint64 from = QFileInfo(truthLog()).size();
        JobStreamer streamer(&robot_.session);
        QSignalSpy done(&streamer, &JobStreamer::finished);
        QSignalSpy failed(&streamer, &JobStreamer::failed);
        bool etaAlwaysKnown = true;
        double lastEta = 1e18;
        bool etaNeverRose = true;
        connect(&streamer, &JobStreamer::progressed, this, [&](const JobProgress& p) {
            etaAlwaysKnown = etaAlwaysKnown && p.etaKnown;
            if (p.etaS > lastEta + 1e-9)
                qInfo("time left rose from %.3f to %.3f s: executing line %llu, lines done %llu", lastEta, p.etaS,
                      (unsigned long long)p.executingLine, (unsigned long long)p.linesDone);
            etaNeverRose = etaNeverRose && p.etaS <= lastEta + 1e-9;
            lastEta = p.etaS;
        });
        const Result r = streamer.runFile(path);
        QVERIFY2(r, qPrintable(r.message()));
        const JobCheck check = streamer.lastCheck();
        QVERIFY2(check.estimateKnown, qPrintable(check.estimateUnknown));
        QCOMPARE(check.homings, homings);
        const quint64 first = firstMoveLine(text);
        const std::optional<double> fromFirstMove = streamer.remainingS(first);
        QVERIFY(fromFirstMove && *fromFirstMove > 10 && *fromFirstMove <= check.estimatedS);
        const int timeoutMs = int(check.estimatedS / kSpeed.toDouble() * 1000 * 4) + 120000;
        QTRY_VERIFY_WITH_TIMEOUT(done.count() + failed.count() > 0, timeoutMs);
        QVERIFY2(failed.isEmpty(), qPrintable(streamer.failure()));
        QVERIFY(etaAlwaysKnown);
        QVERIFY(etaNeverRose);
        QCOMPARE(streamer.progress().etaS, 0.0);

        const Motion m = commandedMotion(truthLog(), from);
        QVERIFY(m.firstS > 0 && m.lastS > m.firstS);
        const double actual = m.lastS - m.firstS;
        qInfo("%s: estimate %.2f s (%.2f s from the first move, line %llu; %llu homing(s) not estimated), robot "
              "%.2f s from the first move to the last (simulated time), %+.2f %%; the commanded point stood still "
              "for %.2f s in stretches over 30 ms (dwells, settling, and any starving of the planner); wall %.1f s",
              qPrintable(file.isEmpty() ? QStringLiteral("2000 moves") : QFileInfo(file).fileName()), check.estimatedS,
              *fromFirstMove, (unsigned long long)first, (unsigned long long)check.homings, actual,
              100.0 * (*fromFirstMove - actual) / actual, m.flatS, streamer.progress().elapsedS);
        QVERIFY2(std::abs(*fromFirstMove - actual) <= 0.05 * actual, "the estimate is more than 5 % off");
    }

    QTemporaryDir dir_;
    SimSession robot_;
};

QTEST_GUILESS_MAIN(TstJobTimeE2e)
#include "tst_job_time_e2e.moc"
