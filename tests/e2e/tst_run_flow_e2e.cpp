// deltactl run's flow against deltasim on a real pty (and --port sim): a robot that is not homed is homed first (said
// on stderr) unless the file homes it before it moves, --no-home refuses with nothing sent, and the check starts from
// the position the robot reports, never from a made-up one. What the robot did comes from deltasim's executed-line
// log, the start from deltactl's own report of the homed position.
#include "deltactl_process.h"
#include "deltasim_process.h"

#include "core/profile/robot_profile.h"
#include "core/program/program_validation.h"

#include <QRegularExpression>
#include <QTemporaryDir>
#include <QTest>

#include <Eigen/Core>

#include <cmath>

namespace {

// The executed lines a job or a homing put there (not the session's queries and modes).
QStringList motionLines(const QStringList& executed) {
    QStringList m;
    for (const QString& l : executed)
        if (l.startsWith(QLatin1Char('G')))
            m << l;
    return m;
}

bool writeFile(const QString& path, const QString& text) {
    QFile f(path);
    return f.open(QIODevice::WriteOnly) && f.write(text.toUtf8()) == text.toUtf8().size();
}

// "position (x, y, z) mm" in deltactl's text.
bool positionIn(const QString& text, const QString& after, Eigen::Vector3d& p) {
    static const QRegularExpression re(QStringLiteral("position \\(([-0-9.]+), ([-0-9.]+), ([-0-9.]+)\\) mm"));
    const QRegularExpressionMatch m = re.match(text, std::max<qsizetype>(0, text.indexOf(after)));
    if (!m.hasMatch())
        return false;
    p = Eigen::Vector3d(m.captured(1).toDouble(), m.captured(2).toDouble(), m.captured(3).toDouble());
    return true;
}

// "checked: N commands, P mm of path" in deltactl's text.
double checkedPathMm(const QString& text) {
    static const QRegularExpression re(QStringLiteral("checked: \\d+ commands, ([0-9.]+) mm of path"));
    const QRegularExpressionMatch m = re.match(text);
    return m.hasMatch() ? m.captured(1).toDouble() : -1;
}

const double kHomeZ = delta::homePositionMm(delta::RobotProfile::thesisPrototype()).z();

} // namespace

class TstRunFlowE2e : public QObject {
    Q_OBJECT

    QTemporaryDir dir_;
    QStringList port(const DeltasimProcess& sim) const { return {QStringLiteral("--port"), sim.linkPath()}; }
    QString job(const QString& name, const QString& text) {
        const QString path = dir_.filePath(name);
        return writeFile(path, text) ? path : QString();
    }

private slots:
    void unhomedRobotIsHomedFirstAndTheCheckStartsThere() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--fast")}, &error), qPrintable(error));
        const double z = std::round(kHomeZ) - 50;
        const QString path =
            job(QStringLiteral("no-g28.gcode"),
                QStringLiteral("G21\nG90\nG1 X10 Y0 Z%1 F3000\nG1 X0 Y10 Z%1\n").arg(z)); // CAM style: no G28
        DeltactlProcess run(dir_.filePath(QStringLiteral("state")));
        const int code = run.run(QStringList{QStringLiteral("run"), path} + port(sim), 120000);
        const QString out = run.output();
        QVERIFY2(code == 0, qPrintable(QStringLiteral("exit %1: %2").arg(code).arg(out)));
        QVERIFY2(out.contains(QLatin1String("deltactl run: the robot is not homed: homing it first (G28)")),
                 qPrintable(out));
        // The robot homed, then ran the job's lines as written, in order.
        const QStringList ran = motionLines(sim.executedLines());
        QVERIFY2(ran.size() == 5 && ran[0] == QLatin1String("G28") && ran[1] == QLatin1String("G21") &&
                     ran[2] == QLatin1String("G90") && ran[3].startsWith(QLatin1String("G1 X10 Y0")) &&
                     ran[4].startsWith(QLatin1String("G1 X0 Y10")),
                 qPrintable(ran.join('\n')));
        // The check's path starts at the position the robot reported after the homing (not at (0, 0, 0), not at
        // the profile's home).
        Eigen::Vector3d homed;
        QVERIFY2(positionIn(out, QStringLiteral("homed;"), homed), qPrintable(out));
        const Eigen::Vector3d a(10, 0, z), b(0, 10, z);
        const double expected = (a - homed).norm() + (b - a).norm();
        QVERIFY2(std::abs(checkedPathMm(out) - expected) < 0.06,
                 qPrintable(QStringLiteral("checked %1 mm, from the homed position %2 mm: %3")
                                .arg(checkedPathMm(out))
                                .arg(expected)
                                .arg(out)));
        QVERIFY2(!out.contains(QLatin1String("start position unknown")), qPrintable(out));
        qInfo("homed at (%.3f, %.3f, %.3f) mm; checked %.1f mm of path, %.3f from there", homed.x(), homed.y(),
              homed.z(), checkedPathMm(out), expected);
    }

    void noHomeRefusesAndSendsNothing() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--instant")}, &error), qPrintable(error));
        const QString path = job(QStringLiteral("no-home.gcode"),
                                 QStringLiteral("G90\nG1 X0 Y0 Z%1 F600\nM280 P0 S40\n").arg(std::round(kHomeZ) - 30));
        const QStringList before = sim.executedLines();
        DeltactlProcess run(dir_.filePath(QStringLiteral("state")));
        const int code =
            run.run(QStringList{QStringLiteral("run"), path, QStringLiteral("--no-home")} + port(sim), 60000);
        const QString out = run.output();
        QCOMPARE(code, 5);
        QVERIFY2(out.contains(QLatin1String("deltactl run: the robot is not homed and --no-home was given: nothing "
                                            "sent; home it (deltactl home) or run without --no-home")),
                 qPrintable(out));
        // Nothing of the job and no homing: no G word at all, no M280, only the session's own queries.
        const QStringList executed = sim.executedLines();
        QVERIFY2(motionLines(executed).isEmpty(), qPrintable(executed.join('\n')));
        QVERIFY2(!executed.contains(QStringLiteral("M280 P0 S40")), qPrintable(executed.join('\n')));
        QVERIFY2(executed.size() >= before.size(), "the log shrank");
        // No record of a run was left (nothing ran): a plain run would not be refused for one.
        QDir jobs(dir_.filePath(QStringLiteral("state/deltastudio/jobs")));
        QVERIFY2(jobs.entryList(QDir::Files | QDir::NoDotAndDotDot).isEmpty(), qPrintable(jobs.entryList().join(' ')));
    }

    void aFileThatHomesBeforeItMovesIsNotHomedTwice() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--instant")}, &error), qPrintable(error));
        const QString path = job(QStringLiteral("own-g28.gcode"),
                                 QStringLiteral("G21 ; mm\nG28\nG1 X0 Y0 Z%1 F600\n").arg(std::round(kHomeZ) - 30));
        DeltactlProcess run(dir_.filePath(QStringLiteral("state")));
        const int code = run.run(QStringList{QStringLiteral("run"), path} + port(sim), 60000);
        const QString out = run.output();
        QVERIFY2(code == 0, qPrintable(QStringLiteral("exit %1: %2").arg(code).arg(out)));
        QVERIFY2(!out.contains(QLatin1String("homing it first")), qPrintable(out));
        QVERIFY2(out.contains(QLatin1String("start position unknown (the robot is not homed): the job homes it in "
                                            "line 2 before it moves")),
                 qPrintable(out));
        const QStringList ran = motionLines(sim.executedLines());
        QVERIFY2(ran.size() == 3 && ran[0] == QLatin1String("G21") && ran[1] == QLatin1String("G28") &&
                     ran[2].startsWith(QLatin1String("G1 X0 Y0")),
                 qPrintable(ran.join('\n')));
    }

    void theCheckStartsFromWhereTheRobotIs() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--fast")}, &error), qPrintable(error));
        const QString state = dir_.filePath(QStringLiteral("state"));
        QCOMPARE(DeltactlProcess(state).run(QStringList{QStringLiteral("home")} + port(sim), 60000), 0);
        const double z = std::round(kHomeZ) - 40;
        DeltactlProcess move(state);
        QCOMPARE(move.run(QStringList{QStringLiteral("move"), QStringLiteral("20"), QStringLiteral("-10"),
                                      QString::number(z)} +
                              port(sim),
                          60000),
                 0);
        Eigen::Vector3d at;
        const QString moved = move.output();
        QVERIFY2(positionIn(moved, QStringLiteral("position"), at), qPrintable(moved));
        const QString path = job(QStringLiteral("from-here.gcode"), QStringLiteral("G1 X0 Y0 Z%1 F3000\n").arg(z));
        const QStringList before = motionLines(sim.executedLines());
        DeltactlProcess run(state);
        const int code = run.run(QStringList{QStringLiteral("run"), path} + port(sim), 60000);
        const QString out = run.output();
        QVERIFY2(code == 0, qPrintable(QStringLiteral("exit %1: %2").arg(code).arg(out)));
        QVERIFY2(!out.contains(QLatin1String("homing")) && !out.contains(QLatin1String("start position unknown")),
                 qPrintable(out));
        // From (20, -10, z) as the robot reported it: about 22.36 mm; from its home it would be over 40.
        const double expected = (Eigen::Vector3d(0, 0, z) - at).norm();
        QVERIFY2(std::abs(checkedPathMm(out) - expected) < 0.06 && expected > 20,
                 qPrintable(
                     QStringLiteral("checked %1 mm, expected %2: %3").arg(checkedPathMm(out)).arg(expected).arg(out)));
        QCOMPARE(motionLines(sim.executedLines()).mid(before.size()),
                 QStringList{QStringLiteral("G1 X0 Y0 Z%1 F3000").arg(z)});
        qInfo("at (%.3f, %.3f, %.3f) mm: checked %.1f mm of path, %.3f from there", at.x(), at.y(), at.z(),
              checkedPathMm(out), expected);
    }

    void portSimIsHomedFirstToo() {
        // The in-process simulated robot starts unhomed every run: a file without G28 runs after the homing.
        const QString path =
            job(QStringLiteral("sim.gcode"), QStringLiteral("G90\nG1 X2 Y0 Z%1 F3000\n").arg(std::round(kHomeZ) - 10));
        DeltactlProcess run(dir_.filePath(QStringLiteral("state")));
        const int code =
            run.run({QStringLiteral("run"), path, QStringLiteral("--port"), QStringLiteral("sim")}, 120000);
        const QString out = run.output();
        QVERIFY2(code == 0, qPrintable(QStringLiteral("exit %1: %2").arg(code).arg(out)));
        QVERIFY2(out.contains(QLatin1String("deltactl run: the robot is not homed: homing it first (G28)")) &&
                     out.contains(QLatin1String("deltactl run: homed; position (")) &&
                     out.contains(QLatin1String("done: 2 commands")),
                 qPrintable(out));
        DeltactlProcess refused(dir_.filePath(QStringLiteral("state")));
        QCOMPARE(refused.run({QStringLiteral("run"), path, QStringLiteral("--port"), QStringLiteral("sim"),
                              QStringLiteral("--no-home")},
                             60000),
                 5);
        QVERIFY2(refused.output().contains(QLatin1String("--no-home was given: nothing sent")),
                 qPrintable(refused.output()));
    }
};

QTEST_GUILESS_MAIN(TstRunFlowE2e)
#include "tst_run_flow_e2e.moc"
