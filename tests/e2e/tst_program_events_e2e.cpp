// The program's own events in a streamed job, against deltasim on a real pty: M2/M30 ends the job there (nothing after
// it reaches the firmware), M0/M1 holds the robot once every move before it is done (the plant's true effector stands
// at the pause's point until the resume) with the line's comment, M117 is a message and is not sent, an M110 in the
// file is not sent (the link numbers its lines: no hang). The same through deltactl run (--resume-on-pause, Enter).
#include "deltactl_process.h"
#include "sim_session.h"

#include "core/profile/robot_profile.h"
#include "core/program/program_validation.h"
#include "device/job_streamer.h"

#include <QFile>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QTest>

#include <cmath>
#include <cstdio>

using namespace delta;
using namespace delta::device;

namespace {

struct Sample {
    double t = 0, x = 0, y = 0, z = 0;
};

// deltasim --truth-log: "t x y z ..." every 5 ms of simulated time (other lines skipped).
std::vector<Sample> truth(const QString& path) {
    std::vector<Sample> out;
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly))
        return out;
    for (const QByteArray& raw : f.readAll().split('\n')) {
        Sample s;
        if (!raw.isEmpty() && std::isdigit(static_cast<unsigned char>(raw[0])) &&
            std::sscanf(raw.constData(), "%lf %lf %lf %lf", &s.t, &s.x, &s.y, &s.z) == 4)
            out.push_back(s);
    }
    return out;
}

double dist(const Sample& s, double x, double y, double z) {
    return std::sqrt((s.x - x) * (s.x - x) + (s.y - y) * (s.y - y) + (s.z - z) * (s.z - z));
}

// The job's lines in the executed-line log (G words, M280, and anything the file had that must not be there).
QStringList jobLines(const QStringList& log) {
    QStringList out;
    for (const QString& l : log)
        if (l.startsWith(QLatin1Char('G')) || l.startsWith(QLatin1String("M280")) ||
            l.startsWith(QLatin1String("M117")) || l.startsWith(QLatin1String("M0")) ||
            l.startsWith(QLatin1String("M30")) || l.startsWith(QLatin1String("M2 ")) || l == QLatin1String("M2"))
            out << l;
    return out;
}

const double kZ = std::round(homePositionMm(RobotProfile::thesisPrototype()).z()) - 40;
const QStringList kFast{QStringLiteral("--fast")};

} // namespace

class TstProgramEventsE2e : public QObject {
    Q_OBJECT

    QTemporaryDir dir_;
    QString write(const QString& name, const QString& text) {
        const QString path = dir_.filePath(name);
        QFile f(path);
        return f.open(QIODevice::WriteOnly) && f.write(text.toUtf8()) > 0 ? path : QString();
    }

private slots:
    void programEndEndsTheJobThere() {
        SimSession robot;
        QString error;
        QVERIFY2(robot.startHomed(kFast, &error), qPrintable(error));
        JobStreamer streamer(&robot.session);
        QSignalSpy finished(&streamer, &JobStreamer::finished);
        QSignalSpy failed(&streamer, &JobStreamer::failed);
        std::vector<std::pair<double, quint64>> fractions; // the fraction and the lines done, by the robot's report
        connect(&streamer, &JobStreamer::progressed, this, [&](const JobProgress& p) {
            fractions.push_back({p.fraction(), p.linesDone});
        });
        const QString job = QStringLiteral("G90\nG1 X10 Y0 Z%1 F3000\nG1 X0 Y10 Z%1\nM30 ; end of program\nG1 X-10 Y0 "
                                           "Z%1\nM280 P0 S20\n")
                                .arg(kZ);
        QVERIFY(streamer.runText(job.toUtf8(), QStringLiteral("m30")));
        QTRY_VERIFY_WITH_TIMEOUT(finished.count() + failed.count() > 0, 60000);
        QVERIFY2(failed.isEmpty(), failed.isEmpty() ? "" : qPrintable(failed.first().first().toString()));
        QTRY_VERIFY_WITH_TIMEOUT(robot.session.protocol()->isIdle(), 5000);
        const QStringList ran = jobLines(robot.sim.executedLines());
        // After the homing: the lines before M30, nothing of M30 or after it.
        QCOMPARE(ran.mid(1), QStringList({QStringLiteral("G90"), QStringLiteral("G1 X10 Y0 Z%1 F3000").arg(kZ),
                                          QStringLiteral("G1 X0 Y10 Z%1").arg(kZ)}));
        QCOMPARE(streamer.progress().fraction(), 1.0);
        // 100 % comes only once line 3, the last before M30, is done.
        QVERIFY(!fractions.empty());
        for (const auto& [fraction, linesDone] : fractions)
            QVERIFY2(fraction < 1.0 || linesDone >= 3,
                     qPrintable(QStringLiteral("100 % with %1 lines done").arg(linesDone)));
        qInfo("%zu progress reports, the last %.3f", fractions.size(), fractions.back().first);
    }

    void pauseHoldsTheRobotAtItsPointUntilResumed() {
        SimSession robot;
        QString error;
        QVERIFY2(robot.start(kFast, &error, DeltasimProcess::Logs::ExecutedAndTruth), qPrintable(error));
        QVERIFY2(homeAndSettle(robot.session, &error), qPrintable(error));
        JobStreamer streamer(&robot.session);
        QSignalSpy paused(&streamer, &JobStreamer::programPaused);
        QSignalSpy messages(&streamer, &JobStreamer::programMessage);
        QSignalSpy finished(&streamer, &JobStreamer::finished);
        QSignalSpy failed(&streamer, &JobStreamer::failed);
        const QString job = QStringLiteral("G90\nG1 X20 Y0 Z%1 F3000\nM117 Drawing the square\nM0 (change the pen)\n"
                                           "M110 N0\nG1 X20 Y20 Z%1\nG1 X0 Y0 Z%1\n")
                                .arg(kZ);
        QVERIFY(streamer.runText(job.toUtf8(), QStringLiteral("m0")));
        QTRY_VERIFY_WITH_TIMEOUT(paused.count() + failed.count() > 0, 60000);
        QVERIFY2(failed.isEmpty(), failed.isEmpty() ? "" : qPrintable(failed.first().first().toString()));
        QCOMPARE(paused.first().at(0).toULongLong(), 4ull);
        QCOMPARE(paused.first().at(1).toString(), QStringLiteral("M0"));
        QCOMPARE(paused.first().at(2).toString(), QStringLiteral("change the pen"));
        QCOMPARE(streamer.state(), JobStreamer::State::Paused);
        QCOMPARE(messages.count(), 1);
        QCOMPARE(messages.first().at(1).toString(), QStringLiteral("Drawing the square"));
        // Held: the plant's true effector stands at the pause's point (20, 0, z) for a second of wall time
        // (--fast: many seconds of the robot's), and nothing after the pause reached the firmware.
        const QStringList before = jobLines(robot.sim.executedLines());
        QTest::qWait(200);
        const std::vector<Sample> a = truth(robot.sim.truthLogPath());
        QTest::qWait(1000);
        const std::vector<Sample> b = truth(robot.sim.truthLogPath());
        QVERIFY(!a.empty() && b.size() > a.size());
        QVERIFY2(dist(a.back(), 20, 0, kZ) < 0.2 && dist(b.back(), 20, 0, kZ) < 0.2 &&
                     dist(a.back(), b.back().x, b.back().y, b.back().z) < 0.02,
                 qPrintable(QStringLiteral("effector (%1, %2, %3) then (%4, %5, %6)")
                                .arg(a.back().x)
                                .arg(a.back().y)
                                .arg(a.back().z)
                                .arg(b.back().x)
                                .arg(b.back().y)
                                .arg(b.back().z)));
        qInfo("held at (%.3f, %.3f, %.3f) mm from t %.2f s to %.2f s of the robot's time", b.back().x, b.back().y,
              b.back().z, a.back().t, b.back().t);
        QCOMPARE(jobLines(robot.sim.executedLines()), before);
        QVERIFY2(before.last() == QStringLiteral("G1 X20 Y0 Z%1 F3000").arg(kZ), qPrintable(before.join('\n')));
        const int m110Before = int(robot.sim.executedLines().count(QStringLiteral("M110 N0")));
        QVERIFY(streamer.resume());
        QTRY_VERIFY_WITH_TIMEOUT(finished.count() + failed.count() > 0, 60000);
        QVERIFY2(failed.isEmpty(), failed.isEmpty() ? "" : qPrintable(failed.first().first().toString()));
        // The rest ran; M117, M0 and the file's M110 never reached the firmware.
        const QStringList ran = jobLines(robot.sim.executedLines());
        QCOMPARE(ran.mid(before.size()),
                 QStringList({QStringLiteral("G1 X20 Y20 Z%1").arg(kZ), QStringLiteral("G1 X0 Y0 Z%1").arg(kZ)}));
        QCOMPARE(int(robot.sim.executedLines().count(QStringLiteral("M110 N0"))), m110Before);
        QVERIFY(robot.sim.executedLines().contains(QStringLiteral("M400")));
    }

    void deltactlShowsThePauseAndTheMessage() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start(kFast, &error, DeltasimProcess::Logs::ExecutedAndTruth), qPrintable(error));
        const QString path = write(QStringLiteral("events.gcode"),
                                   QStringLiteral("G28\nG1 X10 Y0 Z%1 F3000\nM117 Pen 2 next\nM1 ; swap pens\n"
                                                  "G1 X0 Y0 Z%1\nM2\nG1 X30 Y0 Z%1\n")
                                       .arg(kZ));
        const QStringList port{QStringLiteral("--port"), sim.linkPath()};
        // --resume-on-pause: says it and goes on by itself.
        DeltactlProcess auto_(dir_.filePath(QStringLiteral("state")));
        const int code =
            auto_.run(QStringList{QStringLiteral("run"), path, QStringLiteral("--resume-on-pause")} + port, 120000);
        const QString out = auto_.output();
        QVERIFY2(code == 0, qPrintable(QStringLiteral("exit %1: %2").arg(code).arg(out)));
        QVERIFY2(out.contains(QLatin1String("deltactl run: line 3: Pen 2 next")), qPrintable(out));
        QVERIFY2(out.contains(QLatin1String("deltactl run: paused by the program in line 4 (M1): swap pens; resuming "
                                            "(--resume-on-pause)")),
                 qPrintable(out));
        QStringList ran = jobLines(sim.executedLines());
        QCOMPARE(ran, QStringList({QStringLiteral("G28"), QStringLiteral("G1 X10 Y0 Z%1 F3000").arg(kZ),
                                   QStringLiteral("G1 X0 Y0 Z%1").arg(kZ)}));

        // Without it: held until Enter.
        DeltactlProcess run(dir_.filePath(QStringLiteral("state")));
        run.start(QStringList{QStringLiteral("run"), path} + port);
        QVERIFY(run.process.waitForStarted(5000));
        QString said;
        QTRY_VERIFY_WITH_TIMEOUT((said += run.output()).contains(QLatin1String("press Enter to resume")), 60000);
        QVERIFY2(said.contains(QLatin1String("paused by the program in line 4 (M1): swap pens; the robot holds")),
                 qPrintable(said));
        const int held = int(jobLines(sim.executedLines()).size());
        QTest::qWait(1000);
        QCOMPARE(int(jobLines(sim.executedLines()).size()), held); // nothing sent meanwhile
        const std::vector<Sample> t = truth(sim.truthLogPath());
        QVERIFY(!t.empty());
        QVERIFY2(
            dist(t.back(), 10, 0, kZ) < 0.2,
            qPrintable(QStringLiteral("effector at (%1, %2, %3)").arg(t.back().x).arg(t.back().y).arg(t.back().z)));
        run.process.write("\n");
        QVERIFY(run.finish(60000));
        said += run.output();
        QVERIFY2(run.process.exitCode() == 0, qPrintable(said));
        ran = jobLines(sim.executedLines());
        QCOMPARE(ran.mid(held), QStringList({QStringLiteral("G1 X0 Y0 Z%1").arg(kZ)}));
    }
};

QTEST_GUILESS_MAIN(TstProgramEventsE2e)
#include "tst_program_events_e2e.moc"
