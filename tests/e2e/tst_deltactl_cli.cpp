// deltactl run as a user runs it, against deltasim on a real pty: usage and exit codes, ports, home,
// move and jog (a refused target sends nothing), run's validation of a good and a bad file, status
// --json after homing, ik/fk/workspace and their --json shapes. What the firmware executed comes
// from deltasim's exec log, not from deltactl's output.
#include "deltactl_process.h"
#include "deltasim_process.h"

#include <QFile>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QProcess>
#include <QProcessEnvironment>
#include <QTemporaryDir>
#include <QTest>

#include <cmath>

namespace {
using Run = DeltactlRun;

// Lines of the exec log that are motion or homing commands (not the session's queries).
QStringList motionLines(const QStringList& executed) {
    QStringList m;
    for (const QString& l : executed)
        if (l.startsWith(QLatin1String("G0")) || l.startsWith(QLatin1String("G1")) ||
            l.startsWith(QLatin1String("G28")) || l.startsWith(QLatin1String("M1104")))
            m << l;
    return m;
}

QStringList keys(const QJsonObject& o) {
    QStringList k = o.keys();
    k.sort();
    return k;
}

QStringList sorted(QStringList l) {
    l.sort();
    return l;
}
} // namespace

class TstDeltactlCli : public QObject {
    Q_OBJECT

    QTemporaryDir state_; // XDG_STATE_HOME: the job records are this test's own
    QProcessEnvironment env_;

    QStringList port(const DeltasimProcess& sim) const { return {QStringLiteral("--port"), sim.linkPath()}; }

private slots:
    void initTestCase() {
        QVERIFY(state_.isValid());
        env_ = QProcessEnvironment::systemEnvironment();
        env_.insert(QStringLiteral("XDG_STATE_HOME"), state_.path());
    }

    // Usage: no command, --help, a command's help, an unknown command, bad or missing arguments.
    void usageAndArgumentErrors() {
        Run r = runDeltactl({});
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.out.startsWith("Usage: deltactl <command>"), r.both());

        r = runDeltactl({QStringLiteral("--help")});
        QCOMPARE(r.exitCode, 0);
        for (const char* c : {"ik X Y Z", "fk A B C", "workspace", "ports", "status", "home", "clear-alarm",
                              "jog DX DY DZ", "move X Y Z", "grip ANGLE", "run FILE", "pid get C", "settings"})
            QVERIFY2(r.out.contains(QByteArray("\n  ") + c), c);
        QVERIFY2(r.out.contains("Exit codes: 0 done, 1 failed, 2 bad arguments, 3 outside the workspace"), r.both());
        // Every code a command can return is named (docs/device.md, docs/calibration.md).
        for (const char* code :
             {"4 no connection", "5 refused by the robot", "6 link lost", "130 for Ctrl-C", "7 fit refused"})
            QVERIFY2(r.out.contains(code), code);

        r = runDeltactl({QStringLiteral("move"), QStringLiteral("--help")});
        QCOMPARE(r.exitCode, 0);
        QVERIFY2(r.out.startsWith("Usage: deltactl move X Y Z [--feed MM_PER_S]\n"), r.both());
        QCOMPARE(runDeltactl({QStringLiteral("help"), QStringLiteral("move")}).out, r.out);

        r = runDeltactl({QStringLiteral("frobnicate")});
        QCOMPARE(r.exitCode, 2);
        QCOMPARE(r.err.trimmed(), QByteArray("deltactl: unknown command 'frobnicate' (see deltactl --help)"));
        QVERIFY(r.out.isEmpty());

        const struct {
            QStringList args;
            QByteArray message;
        } bad[] = {
            {{"move", "1", "2"}, "deltactl move: expected X Y Z (mm), got 2 arguments (see deltactl move --help)"},
            {{"ik", "1", "abc", "3"}, "deltactl ik: 'abc' is not a number (argument Y)"},
            {{"ik", "0", "0", "100", "--bogus"}, "deltactl ik: unknown option '--bogus' (see deltactl ik --help)"},
            {{"move", "0", "0", "100", "--port"}, "deltactl move: --port needs a value"},
            {{"ik", "0", "0", "100", "--json=yes"}, "deltactl ik: --json takes no value"},
            {{"fk", "1.5", "0", "0"},
             "deltactl fk: '1.5' is not a whole encoder count (argument A; use --mm for drops in mm)"},
            {{"jog", "--runner", "0"},
             "deltactl jog: expected COLUMN (0..2) and a distance D (mm), got 1 argument (see "
             "deltactl jog --help)"},
            {{"run"}, "deltactl run: expected a G-code FILE, got 0 arguments (see deltactl run --help)"},
            {{"run", "x.gcode", "--resume", "--restart"}, "deltactl run: --resume and --restart exclude each other"},
            {{"settings", "wipe"}, "deltactl settings: expected show|store|load|reset"},
            {{"workspace", "--resolution", "0.1"}, "deltactl workspace: --resolution 0.10 mm is outside 0.25 to 50 mm"},
        };
        for (const auto& b : bad) {
            r = runDeltactl(b.args, env_);
            QVERIFY2(r.exitCode == 2,
                     qPrintable(b.args.join(' ') + ": exit " + QString::number(r.exitCode) + "\n" + r.both()));
            QVERIFY2(r.err.trimmed() == b.message, r.both());
        }
    }

    // ik → counts, fk of those counts → the same point; an unreachable point is exit 3 with the reason.
    void kinematicsJsonShapes() {
        Run r = runDeltactl({QStringLiteral("ik"), QStringLiteral("10"), QStringLiteral("-5"), QStringLiteral("150"),
                             QStringLiteral("--json")});
        QCOMPARE(r.exitCode, 0);
        QJsonObject ik = r.json();
        QCOMPARE(keys(ik), sorted({"command", "profile", "target", "reachable", "reason", "column", "message",
                                   "dropsMm", "counts", "jacobianCondition"}));
        QCOMPARE(ik["command"].toString(), QStringLiteral("ik"));
        QCOMPARE(ik["reachable"], QJsonValue(true));
        QVERIFY(ik["column"].isNull());
        QCOMPARE(ik["target"].toObject()["yMm"].toDouble(), -5.0);
        const QJsonArray counts = ik["counts"].toArray();
        QCOMPARE(counts.size(), 3);
        QCOMPARE(ik["dropsMm"].toArray().size(), 3);
        QVERIFY(ik["jacobianCondition"].toDouble() >= 1.0);

        r = runDeltactl({QStringLiteral("fk"), QString::number(counts[0].toInteger()),
                         QString::number(counts[1].toInteger()), QString::number(counts[2].toInteger()),
                         QStringLiteral("--json")});
        QCOMPARE(r.exitCode, 0);
        const QJsonObject fk = r.json();
        QCOMPARE(keys(fk), sorted({"command", "profile", "dropsMm", "solved", "counts", "position", "reachable",
                                   "reason", "column", "message"}));
        QCOMPARE(fk["solved"], QJsonValue(true));
        const QJsonObject p = fk["position"].toObject();
        // Rounded to whole counts: within a count's worth of travel.
        QVERIFY2(std::abs(p["xMm"].toDouble() - 10) < 0.05 && std::abs(p["yMm"].toDouble() + 5) < 0.05 &&
                     std::abs(p["zMm"].toDouble() - 150) < 0.05,
                 r.out.constData());

        // fk --mm of ik's drops: no counts in the answer.
        const QJsonArray drops = ik["dropsMm"].toArray();
        r = runDeltactl({QStringLiteral("fk"), QString::number(drops[0].toDouble(), 'f', 6),
                         QString::number(drops[1].toDouble(), 'f', 6), QString::number(drops[2].toDouble(), 'f', 6),
                         QStringLiteral("--mm"), QStringLiteral("--json")});
        QCOMPARE(r.exitCode, 0);
        QVERIFY(!r.json().contains("counts"));
        QVERIFY(std::abs(r.json()["position"].toObject()["zMm"].toDouble() - 150) < 1e-4);

        // Unreachable: exit 3, the column and the reason; text and JSON say the same.
        r = runDeltactl({QStringLiteral("ik"), QStringLiteral("900"), QStringLiteral("0"), QStringLiteral("150"),
                         QStringLiteral("--json")});
        QCOMPARE(r.exitCode, 3);
        ik = r.json();
        QCOMPARE(ik["reachable"], QJsonValue(false));
        QVERIFY2(!ik["message"].toString().isEmpty() && ik["reason"].toString() != QStringLiteral("ok"),
                 r.out.constData());
        const Run text =
            runDeltactl({QStringLiteral("ik"), QStringLiteral("900"), QStringLiteral("0"), QStringLiteral("150")});
        QCOMPARE(text.exitCode, 3);
        QVERIFY2(text.out.contains(ik["message"].toString().toUtf8()), text.both());

        // fk: links that cannot meet.
        r = runDeltactl({QStringLiteral("fk"), QStringLiteral("0"), QStringLiteral("0"), QStringLiteral("5000"),
                         QStringLiteral("--mm"), QStringLiteral("--json")});
        QCOMPARE(r.exitCode, 3);
        QVERIFY2(r.json()["solved"] == QJsonValue(false) && !r.json().contains("position"), r.both());

        r = runDeltactl({QStringLiteral("workspace"), QStringLiteral("--resolution"), QStringLiteral("5"),
                         QStringLiteral("--z"), QStringLiteral("150"), QStringLiteral("--json")});
        QCOMPARE(r.exitCode, 0);
        const QJsonObject ws = r.json();
        QCOMPARE(keys(ws),
                 sorted({"command", "profile", "resolutionMm", "volumeMm3", "boundsMinMm", "boundsMaxMm", "xyRegion"}));
        QVERIFY(ws["volumeMm3"].toDouble() > 0);
        const QJsonObject slice = ws["xyRegion"].toObject();
        QCOMPARE(slice["zMm"].toDouble(), 150.0);
        QVERIFY(slice["areaMm2"].toDouble() > 0 && slice["polygonCount"].toInt() >= 1);
    }

    // ports: the simulated robot and a running deltasim linked in $XDG_RUNTIME_DIR.
    void portsListsARunningDeltasim() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--fast"), QStringLiteral("--instant")}, &error), qPrintable(error));
        QProcessEnvironment env = env_;
        env.insert(QStringLiteral("XDG_RUNTIME_DIR"), sim.dirPath());
        const Run r = runDeltactl({QStringLiteral("ports"), QStringLiteral("--json")}, env);
        QCOMPARE(r.exitCode, 0);
        QCOMPARE(r.json()["ok"], QJsonValue(true));
        bool simulated = false, linked = false;
        for (const QJsonValue& v : r.json()["ports"].toArray()) {
            const QJsonObject p = v.toObject();
            QCOMPARE(keys(p), sorted({"id", "kind", "label", "description"}));
            simulated |=
                p["id"].toString() == QStringLiteral("sim") && p["kind"].toString() == QStringLiteral("simulated");
            linked |= p["id"].toString() == sim.linkPath() && p["kind"].toString() == QStringLiteral("deltasim") &&
                      p["description"].toString() == QStringLiteral("pty ") + sim.ptyPath();
        }
        QVERIFY2(simulated && linked, r.both());
        const Run text = runDeltactl({QStringLiteral("ports")}, env);
        QCOMPARE(text.exitCode, 0);
        QVERIFY2(text.out.contains((sim.linkPath() + "\tdeltasim\t").toUtf8()), text.both());

        // A port that is not there: exit 4, nothing else.
        const Run none =
            runDeltactl({QStringLiteral("status"), QStringLiteral("--port"), sim.dirPath() + "/no-such-port"}, env_);
        QVERIFY2(none.exitCode == 4 && none.err.startsWith("deltactl status: "), none.both());
    }

    // Motion on deltasim: refused before homing; home; move and jog; refused targets send nothing.
    void motionCommandsOnDeltasim() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--fast"), QStringLiteral("--instant")}, &error), qPrintable(error));

        // Not homed: the session refuses the move (exit 5), no motion reaches the firmware.
        Run r = runDeltactl(
            QStringList{QStringLiteral("move"), QStringLiteral("0"), QStringLiteral("0"), QStringLiteral("150")} +
                port(sim),
            env_);
        QVERIFY2(r.exitCode == 5 && r.err.startsWith("deltactl move: "), r.both());
        QVERIFY2(motionLines(sim.executedLines()).isEmpty(), qPrintable(sim.executedLines().join('\n')));

        r = runDeltactl(QStringList{QStringLiteral("home")} + port(sim), env_);
        QVERIFY2(r.exitCode == 0, r.both());
        QVERIFY2(r.out.startsWith("position ("), r.both());
        QStringList moves = motionLines(sim.executedLines());
        QVERIFY2(moves.size() == 1 && moves[0].startsWith(QLatin1String("G28")), qPrintable(moves.join('\n')));

        r = runDeltactl(QStringList{QStringLiteral("status"), QStringLiteral("--json")} + port(sim), env_);
        QCOMPARE(r.exitCode, 0);
        QJsonObject s = r.json();
        QCOMPARE(keys(s), sorted({"ok", "firmware", "dialect", "protocolVersion", "crcFraming", "capabilities", "state",
                                  "alarm", "homed", "position", "switches"}));
        QCOMPARE(s["ok"], QJsonValue(true));
        QCOMPARE(s["dialect"].toString(), QStringLiteral("DeltaStudio"));
        QCOMPARE(s["protocolVersion"].toString(), QStringLiteral("1"));
        QVERIFY2(s["firmware"].toString().startsWith(QLatin1String("DeltaStudio")), r.out.constData());
        QCOMPARE(s["state"].toString(), QStringLiteral("idle"));
        QCOMPARE(s["homed"], QJsonValue(true));
        QVERIFY(s["alarm"].isNull());
        QVERIFY(!s["capabilities"].toArray().isEmpty());
        QCOMPARE(s["switches"].toArray().size(), 3);
        QJsonObject pos = s["position"].toObject();
        QCOMPARE(keys(pos), sorted({"known", "xMm", "yMm", "zMm", "counts"}));
        QCOMPARE(pos["known"], QJsonValue(true));
        QCOMPARE(pos["counts"].toArray().size(), 3);
        const double homeZ = pos["zMm"].toDouble();

        // A reachable move: the firmware executes it and deltactl prints where the robot is.
        const double z = std::round(homeZ) - 20; // Z is up: the home is at the top
        r = runDeltactl(QStringList{QStringLiteral("move"), QStringLiteral("10"), QStringLiteral("-5"),
                                    QString::number(z), QStringLiteral("--json")} +
                            port(sim),
                        env_);
        QVERIFY2(r.exitCode == 0, r.both());
        pos = r.json()["position"].toObject();
        QVERIFY2(std::abs(pos["xMm"].toDouble() - 10) < 0.2 && std::abs(pos["yMm"].toDouble() + 5) < 0.2 &&
                     std::abs(pos["zMm"].toDouble() - z) < 0.2,
                 r.out.constData());
        moves = motionLines(sim.executedLines());
        QVERIFY2(moves.size() == 2 && moves[1].startsWith(QLatin1String("G1")) &&
                     moves[1].contains(QLatin1String("X10")) && moves[1].contains(QLatin1String("Y-5")),
                 qPrintable(moves.join('\n')));

        // Outside the workspace: exit 3, the precise reason, and nothing executed.
        const int executedBefore = int(sim.executedLines().size());
        r = runDeltactl(
            QStringList{QStringLiteral("move"), QStringLiteral("900"), QStringLiteral("0"), QString::number(z)} +
                port(sim),
            env_);
        QVERIFY2(r.exitCode == 3, r.both());
        QVERIFY2(r.err.startsWith(QByteArray("deltactl move: cannot move: (900, 0, ") + QByteArray::number(z) +
                                  ") is outside the workspace: column A: the link (") &&
                     r.err.contains(" mm) cannot reach: the effector joint is "),
                 r.both());
        QVERIFY(r.out.isEmpty());
        QCOMPARE(motionLines(sim.executedLines()), moves);
        r = runDeltactl(QStringList{QStringLiteral("move"), QStringLiteral("900"), QStringLiteral("0"),
                                    QString::number(z), QStringLiteral("--json")} +
                            port(sim),
                        env_);
        QCOMPARE(r.exitCode, 3);
        QCOMPARE(keys(r.json()), sorted({"ok", "error", "exit"}));
        QVERIFY(r.json()["error"].toString().contains(QLatin1String("is outside the workspace: ")));
        QCOMPARE(r.json()["exit"].toInt(), 3);
        r = runDeltactl(
            QStringList{QStringLiteral("jog"), QStringLiteral("900"), QStringLiteral("0"), QStringLiteral("0")} +
                port(sim),
            env_);
        QVERIFY2(r.exitCode == 3 && r.err.startsWith("deltactl jog: ") && r.err.contains("outside the workspace"),
                 r.both());
        QCOMPARE(motionLines(sim.executedLines()), moves);
        // The refused commands' own lines: none of their targets reached the firmware.
        for (const QString& l : sim.executedLines().mid(executedBefore))
            QVERIFY2(!l.contains(QLatin1String("X900")) && !l.contains(QLatin1String("X910")), qPrintable(l));

        // A relative jog and a runner jog: executed, and the position follows.
        r = runDeltactl(QStringList{QStringLiteral("jog"), QStringLiteral("-10"), QStringLiteral("5"),
                                    QStringLiteral("0"), QStringLiteral("--json")} +
                            port(sim),
                        env_);
        QVERIFY2(r.exitCode == 0, r.both());
        pos = r.json()["position"].toObject();
        QVERIFY2(std::abs(pos["xMm"].toDouble()) < 0.2 && std::abs(pos["yMm"].toDouble()) < 0.2, r.out.constData());
        QCOMPARE(motionLines(sim.executedLines()).size(), 3);
        const QJsonArray countsBefore = pos["counts"].toArray();
        r = runDeltactl(QStringList{QStringLiteral("jog"), QStringLiteral("--runner"), QStringLiteral("1"),
                                    QStringLiteral("2"), QStringLiteral("--json")} +
                            port(sim),
                        env_);
        QVERIFY2(r.exitCode == 0, r.both());
        moves = motionLines(sim.executedLines());
        QVERIFY2(moves.size() == 4 && moves[3].startsWith(QLatin1String("M1104")), qPrintable(moves.join('\n')));
        const QJsonArray countsAfter = r.json()["position"].toObject()["counts"].toArray();
        QVERIFY2(countsAfter[1].toInteger() != countsBefore[1].toInteger() &&
                     std::abs(countsAfter[0].toInteger() - countsBefore[0].toInteger()) < 5,
                 r.out.constData());
    }

    // grip, settings and clear-alarm: what the firmware executed, and what it was never sent.
    void gripSettingsAndClearAlarm() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--fast"), QStringLiteral("--instant")}, &error), qPrintable(error));
        Run r = runDeltactl(QStringList{QStringLiteral("grip"), QStringLiteral("90")} + port(sim), env_);
        QVERIFY2(r.exitCode == 0 &&
                     r.out.trimmed() ==
                         "gripper commanded to 90.0° (the firmware took M280; it reports no servo angle)",
                 r.both());
        QVERIFY2(sim.executedLines().contains(QStringLiteral("M280 P0 S90")),
                 qPrintable(sim.executedLines().join('\n')));

        // Outside 0..180: bad input, refused before connecting (exit 2, as any bad argument), nothing sent.
        r = runDeltactl(
            QStringList{QStringLiteral("grip"), QStringLiteral("200"), QStringLiteral("--json")} + port(sim), env_);
        QCOMPARE(r.exitCode, 2);
        QCOMPARE(r.json()["error"].toString(),
                 QStringLiteral("cannot move the gripper: 200° is outside 0..180° (argument ANGLE); nothing sent"));
        QCOMPARE(r.json()["exit"].toInt(), 2);
        r = runDeltactl(QStringList{QStringLiteral("grip"), QStringLiteral("-1")} + port(sim), env_);
        QVERIFY2(
            r.exitCode == 2 &&
                r.err.trimmed() ==
                    "deltactl grip: cannot move the gripper: -1° is outside 0..180° (argument ANGLE); nothing sent",
            r.both());
        for (const QString& l : sim.executedLines())
            QVERIFY2(!l.startsWith(QLatin1String("M280")) || l == QStringLiteral("M280 P0 S90"), qPrintable(l));

        r = runDeltactl(QStringList{QStringLiteral("settings"), QStringLiteral("--json")} + port(sim), env_);
        QVERIFY2(r.exitCode == 0, r.both());
        const QJsonArray settings = r.json()["settings"].toArray();
        int geometry = 0;
        for (const QJsonValue& v : settings)
            geometry += v.toString().startsWith(QLatin1String("echo:M665 C")) ? 1 : 0;
        QVERIFY2(geometry == 3, r.out.constData()); // one M665 line per column
        QVERIFY(sim.executedLines().contains(QStringLiteral("M503")));
        QVERIFY(!sim.executedLines().contains(QStringLiteral("M500")));

        r = runDeltactl(QStringList{QStringLiteral("clear-alarm")} + port(sim), env_);
        QVERIFY2(r.exitCode == 5 && r.err.trimmed() == "deltactl clear-alarm: cannot clear an alarm: there is none",
                 r.both());
        QVERIFY(!sim.executedLines().contains(QStringLiteral("M999")));
    }

    // pid step writes the capture as CSV (saved atomically: no temporary file left), one row per
    // sample the firmware sent; bad numbers are usage errors before anything is sent.
    void pidStepWritesTheCapture() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--fast"), QStringLiteral("--instant")}, &error), qPrintable(error));
        QTemporaryDir dir;
        const QString csv = dir.filePath(QStringLiteral("step.csv"));
        QVERIFY(runDeltactl(QStringList{QStringLiteral("home")} + port(sim), env_).exitCode == 0); // M1101 needs it
        Run r = runDeltactl(QStringList{QStringLiteral("pid"), QStringLiteral("step"), QStringLiteral("0"),
                                        QStringLiteral("200"), QStringLiteral("300"), QStringLiteral("--decimation"),
                                        QStringLiteral("2"), QStringLiteral("--out"), csv, QStringLiteral("--json")} +
                                port(sim),
                            env_);
        QVERIFY2(r.exitCode == 0, r.both());
        QCOMPARE(keys(r.json()), sorted({"ok", "samples", "file"}));
        const int samples = r.json()["samples"].toInt();
        QCOMPARE(samples, 150); // 300 ms at the 1 kHz control rate, every second sample
        QFile f(csv);
        QVERIFY(f.open(QIODevice::ReadOnly));
        const QList<QByteArray> rows = f.readAll().trimmed().split('\n');
        QCOMPARE(rows.size(), samples + 1);
        QCOMPARE(rows[0], QByteArray("index,time_us,setpoint_counts,position_counts,output_pwm"));
        QCOMPARE(rows[1].split(',').size(), 5);
        QVERIFY(!QFile::exists(csv + QStringLiteral(".tmp")));
        QVERIFY(sim.executedLines().contains(QStringLiteral("M1101 C0 S200 T300 R2")));

        const int executed = int(sim.executedLines().size());
        r = runDeltactl(QStringList{QStringLiteral("pid"), QStringLiteral("step"), QStringLiteral("0"),
                                    QStringLiteral("2x"), QStringLiteral("300"), QStringLiteral("--out"), csv} +
                            port(sim),
                        env_);
        QVERIFY2(r.exitCode == 2 && r.err.trimmed() == "deltactl pid: '2x' is not a number (argument COUNTS)",
                 r.both());
        QCOMPARE(int(sim.executedLines().size()), executed);
    }

    // accuracy on deltasim (device::MeasurementRun): homes, moves to each target, takes the counts the
    // robot reports there and, with the plant's true geometry, the true position; --out is the
    // points file. A target outside the workspace is exit 3 before anything is sent.
    void accuracyRunsOnTheRobot() {
        DeltasimProcess sim;
        QString error;
        QTemporaryDir dir;
        const QString truth = dir.filePath(QStringLiteral("truth.params"));
        QVERIFY2(sim.start({QStringLiteral("--fast"), QStringLiteral("--dump-params"), truth}, &error),
                 qPrintable(error));
        Run r = runDeltactl(
            QStringList{QStringLiteral("accuracy"), QStringLiteral("--targets"), QStringLiteral("0,0,150;900,0,150")} +
                port(sim),
            env_);
        QVERIFY2(r.exitCode == 3 && r.err.startsWith("deltactl accuracy: target (900, 0, 150): "), r.both());
        QVERIFY(motionLines(sim.executedLines()).isEmpty());

        const QString points = dir.filePath(QStringLiteral("points.csv"));
        r = runDeltactl(QStringList{QStringLiteral("accuracy"), QStringLiteral("--targets"),
                                    QStringLiteral("0,0,150;20,-10,140"), QStringLiteral("--true-geometry"), truth,
                                    QStringLiteral("--out"), points, QStringLiteral("--json")} +
                            port(sim),
                        env_);
        QVERIFY2(r.exitCode == 0, r.both());
        const QJsonArray rows = r.json()["rows"].toArray();
        QCOMPARE(rows.size(), 2);
        const QStringList moves = motionLines(sim.executedLines());
        QVERIFY2(moves.size() == 3 && moves[0].startsWith(QLatin1String("G28")) &&
                     moves[1].startsWith(QLatin1String("G1 X0 Y0 Z150")) &&
                     moves[2].startsWith(QLatin1String("G1 X20 Y-10 Z140")),
                 qPrintable(moves.join('\n')));
        for (const QJsonValue& v : rows) {
            const QJsonObject row = v.toObject();
            const QJsonArray target = row["target"].toArray(), measured = row["measured"].toArray();
            for (int k = 0; k < 3; ++k) // the true position is within a millimetre of the target
                QVERIFY2(std::abs(measured[k].toDouble() - target[k].toDouble()) < 1.0, r.out.constData());
            QVERIFY(row["reachedCounts"].toArray()[0].toDouble() > 0);
        }
        QFile f(points);
        QVERIFY(f.open(QIODevice::ReadOnly));
        QCOMPARE(f.readAll().trimmed().split('\n').size(), 3); // header and two points
        QVERIFY(!QFile::exists(points + QStringLiteral(".tmp")));
    }

    // calibration-plan: every target it plans is one ik calls reachable.
    void calibrationPlanTargetsAreReachable() {
        Run r = runDeltactl({QStringLiteral("calibration-plan"), QStringLiteral("--count"), QStringLiteral("4"),
                             QStringLiteral("--json")});
        QCOMPARE(r.exitCode, 0);
        const QJsonArray targets = r.json()["targets"].toArray();
        QCOMPARE(targets.size(), 4);
        for (const QJsonValue& t : targets) {
            const QJsonArray p = t.toArray();
            QCOMPARE(p.size(), 3);
            const Run ik = runDeltactl({QStringLiteral("ik"), QString::number(p[0].toDouble()),
                                        QString::number(p[1].toDouble()), QString::number(p[2].toDouble())});
            QVERIFY2(ik.exitCode == 0, ik.both());
        }
        r = runDeltactl({QStringLiteral("calibration-plan"), QStringLiteral("--count"), QStringLiteral("0")});
        QCOMPARE(r.exitCode, 2);
        QCOMPARE(r.err.trimmed(), QByteArray("deltactl calibration-plan: --count must be a whole number 1..100"));
    }

    // run's validation: a bad file is refused line by line (file: line: text: why), nothing sent;
    // a good one runs and leaves no job record.
    void runValidatesBeforeSending() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--fast"), QStringLiteral("--instant")}, &error), qPrintable(error));
        QVERIFY(runDeltactl(QStringList{QStringLiteral("home")} + port(sim), env_).exitCode == 0);
        const QStringList homed = motionLines(sim.executedLines());
        const Run st = runDeltactl(QStringList{QStringLiteral("status"), QStringLiteral("--json")} + port(sim), env_);
        const double z = std::round(st.json()["position"].toObject()["zMm"].toDouble()) - 20;

        QTemporaryDir dir;
        const QString badFeed = QStringLiteral("G1 X0 Y0 Z%1 F-3").arg(z);
        const QString bad = dir.filePath(QStringLiteral("bad.gcode"));
        {
            QFile f(bad);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write(QStringLiteral("G90\nG1 X0 Y0 Z%1 F600\nG1 X900 Y0 Z%1\n%2\n").arg(z).arg(badFeed).toUtf8());
        }
        Run r = runDeltactl(QStringList{QStringLiteral("run"), bad} + port(sim), env_);
        QVERIFY2(r.exitCode == 3, r.both());
        QVERIFY2(
            r.err.startsWith(
                (QStringLiteral("deltactl run: %1: 2 line(s) refused before sending:\nline 3: 'G1 X900 Y0 Z").arg(bad))
                    .toUtf8()),
            r.both());
        QVERIFY2(r.err.contains(QStringLiteral("\nline 4: '%1': column %2: feed rate F must be positive")
                                    .arg(badFeed)
                                    .arg(badFeed.indexOf('F') + 1)
                                    .toUtf8()),
                 r.both());
        QCOMPARE(motionLines(sim.executedLines()), homed);

        r = runDeltactl(QStringList{QStringLiteral("run"), bad, QStringLiteral("--json")} + port(sim), env_);
        QCOMPARE(r.exitCode, 3);
        const QJsonObject j = r.json();
        QCOMPARE(keys(j), sorted({"ok", "error", "problems", "exit"}));
        const QJsonArray problems = j["problems"].toArray();
        QCOMPARE(problems.size(), 2);
        QCOMPARE(keys(problems[0].toObject()), sorted({"line", "text", "reason"}));
        QCOMPARE(problems[0].toObject()["line"].toInt(), 3);
        QVERIFY(problems[0].toObject()["reason"].toString().contains(QLatin1String("workspace")));
        QCOMPARE(problems[1].toObject()["line"].toInt(), 4);
        QVERIFY2(problems[1].toObject()["reason"].toString().endsWith(QLatin1String("feed rate F must be positive")),
                 r.out.constData());
        QCOMPARE(motionLines(sim.executedLines()), homed);
        QVERIFY(QDir(state_.path()).entryList(QDir::Files | QDir::NoDotAndDotDot).isEmpty());

        // A file that is not there: exit 1.
        r = runDeltactl(QStringList{QStringLiteral("run"), dir.filePath(QStringLiteral("missing.gcode"))} + port(sim),
                        env_);
        QVERIFY2(r.exitCode == 1 && r.err.startsWith("deltactl run: "), r.both());

        // A good file: every move executed, in order, and no record left.
        const QString good = dir.filePath(QStringLiteral("good.gcode"));
        {
            QFile f(good);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write(QStringLiteral("G90\nG1 X5 Y0 Z%1 F600\nG1 X0 Y5 Z%1\nG1 X0 Y0 Z%1\n").arg(z).toUtf8());
        }
        r = runDeltactl(QStringList{QStringLiteral("run"), good, QStringLiteral("--json")} + port(sim), env_);
        QVERIFY2(r.exitCode == 0, r.both());
        QCOMPARE(r.json()["ok"], QJsonValue(true));
        QCOMPARE(r.json()["commands"].toInt(), 4);
        const QStringList ran = motionLines(sim.executedLines()).mid(homed.size());
        QVERIFY2(ran.size() == 3 && ran[0].startsWith(QStringLiteral("G1 X5 Y0 Z%1").arg(z)) &&
                     ran[1].startsWith(QStringLiteral("G1 X0 Y5")) && ran[2].startsWith(QStringLiteral("G1 X0 Y0")),
                 qPrintable(ran.join('\n')));
        QDir jobs(state_.filePath(QStringLiteral("deltastudio/jobs")));
        QVERIFY2(jobs.entryList(QDir::Files | QDir::NoDotAndDotDot).isEmpty(), qPrintable(jobs.entryList().join(' ')));
    }
};

QTEST_GUILESS_MAIN(TstDeltactlCli)
#include "tst_deltactl_cli.moc"
