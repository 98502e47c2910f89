// End-to-end tests of the job progress from the robot's own report (Cap:EXEC_REPORT): deltasim on a real pty, the
// whole device layer; the truth is deltasim's --truth-log (the plant's effector every 1 ms of simulated time, and
// each executing-line report with the simulated time it left at).
#include "deltactl_process.h"
#include "sim_session.h"

#include "core/program/program_validation.h"
#include "device/frame.h"
#include "device/job_streamer.h"
#include "device/robot_session.h"

#include <QFile>
#include <QProcess>
#include <QRegularExpression>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QTest>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <vector>

using namespace delta;
using namespace delta::device;

namespace {

const QString kDrawingJob = QStringLiteral(DELTA_JOBS_DIR "/thesis-drawing.gcode");
const QString kPickPlaceJob = QStringLiteral(DELTA_JOBS_DIR "/thesis-pick-place.gcode");
const QStringList kAt20x{QStringLiteral("--speed"), QStringLiteral("20")};
constexpr auto kWithTruth = DeltasimProcess::Logs::ExecutedAndTruth;

using V3 = Eigen::Vector3d;

// The job's wire commands (M1108's numbering: 1 = the first), each with the move it makes (if any).
struct Command {
    QString text;
    quint64 sourceLine = 0;
    bool move = false;
    V3 from{0, 0, 0}, to{0, 0, 0};
};

std::vector<Command> wireCommands(const QString& path, const V3& home) {
    QFile f(path);
    std::vector<Command> out;
    if (!f.open(QIODevice::ReadOnly))
        return out;
    V3 at = home;
    quint64 sourceLine = 0;
    while (!f.atEnd()) {
        const QByteArray raw = f.readLine().trimmed();
        ++sourceLine;
        const std::string c = cleanCommand(std::string_view(raw.constData(), std::size_t(raw.size())));
        if (c.empty())
            continue;
        Command cmd;
        cmd.sourceLine = sourceLine;
        cmd.text = QString::fromStdString(c);
        const QStringList w = cmd.text.split(QLatin1Char(' '), Qt::SkipEmptyParts);
        if (w[0] == QLatin1String("G28")) {
            at = home;
        } else if (w[0] == QLatin1String("G0") || w[0] == QLatin1String("G1")) {
            V3 to = at;
            for (const QString& x : w.mid(1)) {
                const int axis = x[0] == QLatin1Char('X')   ? 0
                                 : x[0] == QLatin1Char('Y') ? 1
                                 : x[0] == QLatin1Char('Z') ? 2
                                                            : -1;
                if (axis >= 0)
                    to[axis] = x.mid(1).toDouble();
            }
            if ((to - at).norm() > 1e-4) {
                cmd.move = true;
                cmd.from = at;
                cmd.to = to;
            }
            at = to;
        }
        out.push_back(cmd);
    }
    return out;
}

double offSegment(const V3& p, const Command& c) {
    const V3 d = c.to - c.from;
    const double t = std::clamp((p - c.from).dot(d) / d.squaredNorm(), 0.0, 1.0);
    return (p - (c.from + t * d)).norm();
}

struct Sample {
    double t;
    V3 effector;
};
struct SimReport {
    double t;
    QString text;
    ExecReport r;
};

struct Truth {
    std::vector<Sample> samples;
    std::vector<SimReport> reports;
    static Truth read(const QString& path) {
        Truth tr;
        QFile f(path);
        if (!f.open(QIODevice::ReadOnly))
            return tr;
        while (!f.atEnd()) {
            const QByteArray line = f.readLine().trimmed();
            if (line.startsWith("exec ")) {
                const int sp = line.indexOf(' ', 5);
                SimReport s;
                s.t = line.mid(5, sp - 5).toDouble();
                s.text = QString::fromLatin1(line.mid(sp + 1));
                if (parseExecReport(s.text, s.r))
                    tr.reports.push_back(s);
                continue;
            }
            if (line.startsWith("byte "))
                continue;
            double t, x, y, z;
            if (std::sscanf(line.constData(), "%lf %lf %lf %lf", &t, &x, &y, &z) == 4)
                tr.samples.push_back({t, V3(x, y, z)});
        }
        return tr;
    }
};

// The index (in `moves`, the job's moves in order) of the move the effector is on at each sample,
// never going back (-1 before the first): of the current move and the next three, those about as
// near as the nearest (0.1 mm; a move that goes back along the last one is as near), and of those
// the one whose direction the effector is moving in (at rest: the current one, if it is among them).
std::vector<int> trueMoves(const Truth& tr, const std::vector<const Command*>& moves) {
    std::vector<int> out;
    int k = -1;
    std::size_t back = 0;
    for (std::size_t i = 0; i < tr.samples.size(); ++i) {
        const Sample& s = tr.samples[i];
        while (back + 1 < i && tr.samples[back + 1].t <= s.t - 0.03)
            ++back;
        const double dt = s.t - tr.samples[back].t;
        const V3 v = dt > 0 ? V3((s.effector - tr.samples[back].effector) / dt) : V3(0, 0, 0);
        const int first = std::max(k, 0);
        const int last = std::min<int>(int(moves.size()) - 1, k + 3);
        double nearest = 1e9;
        for (int j = first; j <= last; ++j)
            nearest = std::min(nearest, offSegment(s.effector, *moves[std::size_t(j)]));
        if (nearest > 1.5) { // on none of them (homing, before the first move)
            out.push_back(k);
            continue;
        }
        int best = -1;
        double bestDot = -2;
        for (int j = first; j <= last; ++j) {
            if (offSegment(s.effector, *moves[std::size_t(j)]) > nearest + 0.1)
                continue;
            if (v.norm() < 1.0) { // at rest: stay where it is if it can
                if (j == k || best < 0)
                    best = j;
                if (j == k)
                    break;
                continue;
            }
            const Command& c = *moves[std::size_t(j)];
            const double dot = v.normalized().dot((c.to - c.from).normalized());
            if (dot > bestDot + 1e-6) {
                bestDot = dot;
                best = j;
            }
        }
        k = std::max(k, best);
        out.push_back(k);
    }
    return out;
}

// What a test saw on the host side.
struct HostLog {
    std::vector<ExecReport> reports;
    std::vector<JobProgress> progress;
    std::vector<std::size_t> reportsBefore; // per progress: the reports the host had then
    std::vector<bool> finished;             // per progress: the job had ended (M400's ok)

    // Records the robot's reports to `session` and each progress update of `streamer`; `seeEnd`: whether the job
    // had ended is taken from the streamer (else recorded as not ended).
    void listen(QObject* context, RobotSession& session, const JobStreamer& streamer, bool seeEnd) {
        QObject::connect(&session, &RobotSession::executionReported, context,
                         [this](const ExecReport& r) { reports.push_back(r); });
        QObject::connect(&streamer, &JobStreamer::progressed, context, [this, &streamer, seeEnd](const JobProgress& p) {
            progress.push_back(p);
            reportsBefore.push_back(reports.size());
            finished.push_back(seeEnd && streamer.state() == JobStreamer::State::Done);
        });
    }
};

struct Run {
    std::vector<Command> commands;
    std::vector<const Command*> moves;
    std::vector<int> moveOfCommand; // per command (0-based): the last move at or before it (-1: none)
    double pathTotalMm = 0;
    std::vector<double> pathBefore; // per command: the job's path before it
};

Run prepare(const QString& job, const RobotProfile& profile) {
    Run run;
    run.commands = wireCommands(job, homePositionMm(profile));
    int last = -1;
    double path = 0;
    for (const Command& c : run.commands) {
        run.pathBefore.push_back(path);
        if (c.move) {
            run.moves.push_back(&c);
            last = int(run.moves.size()) - 1;
            path += (c.to - c.from).norm();
        }
        run.moveOfCommand.push_back(last);
    }
    run.pathTotalMm = path;
    return run;
}

// The checks of a run: every report the firmware sent (truth log, simulated time) names a command
// whose move is within one move of the effector's; the host got the same reports in the same order;
// each progress the host gave is monotonic and inside the reported command's share of the path.
QString checkRun(const Run& run, const Truth& tr, const HostLog& host, quint64 countOffset) {
    const std::vector<int> truth = trueMoves(tr, run.moves);
    if (tr.reports.empty())
        return QStringLiteral("no executing-line report in the truth log");
    std::size_t si = 0;
    for (std::size_t i = 0; i < tr.reports.size(); ++i) {
        const SimReport& r = tr.reports[i];
        while (si + 1 < tr.samples.size() && tr.samples[si + 1].t <= r.t)
            ++si;
        if (r.r.line <= countOffset)
            continue;                                   // J0 (nothing ran yet)
        const quint64 cmd = r.r.line - countOffset - 1; // 0-based job command
        if (cmd >= run.commands.size())
            continue; // the streamer's closing M400
        const int reported = run.moveOfCommand[cmd];
        const int actual = truth[si];
        if (std::abs(reported - actual) > 1)
            return QStringLiteral("report %1 at t=%2 s '%3' (move %4) but the effector is on move %5 at (%6, %7, %8)")
                .arg(i)
                .arg(r.t)
                .arg(r.text)
                .arg(reported)
                .arg(actual)
                .arg(tr.samples[si].effector.x())
                .arg(tr.samples[si].effector.y())
                .arg(tr.samples[si].effector.z());
    }
    // The host saw exactly what the firmware sent.
    if (host.reports.size() != tr.reports.size())
        return QStringLiteral("the host got %1 reports, the firmware sent %2")
            .arg(host.reports.size())
            .arg(tr.reports.size());
    for (std::size_t i = 0; i < host.reports.size(); ++i)
        if (host.reports[i].line != tr.reports[i].r.line || host.reports[i].perMille != tr.reports[i].r.perMille)
            return QStringLiteral("report %1 differs: host J%2 P%3, firmware '%4'")
                .arg(i)
                .arg(host.reports[i].line)
                .arg(host.reports[i].perMille)
                .arg(tr.reports[i].text);
    double last = -1;
    for (std::size_t i = 0; i < host.progress.size(); ++i) {
        const JobProgress& p = host.progress[i];
        if (!p.robotReported)
            return QStringLiteral("progress %1 is not the robot's").arg(i);
        const double f = p.fraction();
        if (f + 1e-12 < last)
            return QStringLiteral("progress %1 went back: %2 after %3").arg(i).arg(f).arg(last);
        last = f;
        if (host.finished[i] || host.reportsBefore[i] == 0)
            continue;
        // The bar is inside the share of the path of the command the robot last reported.
        const ExecReport& r = host.reports[host.reportsBefore[i] - 1];
        if (r.line <= countOffset || r.line - countOffset - 1 >= run.commands.size())
            continue;
        const std::size_t cmd = std::size_t(r.line - countOffset - 1);
        const Command& c = run.commands[cmd];
        const double lo = run.pathBefore[cmd] / run.pathTotalMm;
        const double hi = (run.pathBefore[cmd] + (c.move ? (c.to - c.from).norm() : 0.0)) / run.pathTotalMm;
        if (f < lo - 1e-3 || f > hi + 1e-3)
            return QStringLiteral("progress %1: the bar at %2, the robot reported J%3 P%4 (%5 .. %6 of the path)")
                .arg(i)
                .arg(f)
                .arg(r.line)
                .arg(r.perMille)
                .arg(lo)
                .arg(hi);
        if (p.executingLine != 0 && !r.finished() && c.text.isEmpty())
            return QStringLiteral("progress %1: no command").arg(i);
    }
    return {};
}

} // namespace

class TstExecProgressE2e : public QObject {
    Q_OBJECT

    // Runs `job` (a file) to its end on deltasim; checks as checkRun says, and that the bar reached
    // 100 % only with the robot's last report.
    void runJob(const QString& job, const QStringList& simArgs) {
        SimSession robot;
        QString error;
        QVERIFY2(robot.start(simArgs, &error, kWithTruth), qPrintable(error));
        QVERIFY(robot.session.firmware().execReport);
        const QString truthPath = robot.sim.truthLogPath();
        const Run run = prepare(job, robot.session.profile());
        QVERIFY(run.moves.size() >= 5);
        HostLog host;
        JobStreamer streamer(&robot.session);
        host.listen(this, robot.session, streamer, true);
        QSignalSpy done(&streamer, &JobStreamer::finished);
        QSignalSpy failed(&streamer, &JobStreamer::failed);
        const Result r = streamer.runFile(job);
        QVERIFY2(r, qPrintable(r.message()));
        QVERIFY2(done.wait(600000) || done.count() == 1,
                 qPrintable(QStringLiteral("state %1: %2").arg(int(streamer.state())).arg(streamer.failure())));
        QCOMPARE(failed.count(), 0);
        QTest::qWait(300); // the last report's bytes
        const Truth tr = Truth::read(truthPath);
        const QString why = checkRun(run, tr, host, 0);
        QVERIFY2(why.isEmpty(), qPrintable(why));
        QVERIFY(host.progress.size() >= 10);
        QCOMPARE(streamer.progress().fraction(), 1.0);
        // Time left counts down with what the robot executed, and is not 0 before its last move.
        const quint64 lastMove = quint64(run.moves.back() - &run.commands[0]) + 1; // its job line
        double lastEta = 1e18;
        for (std::size_t i = 0; i < host.progress.size(); ++i) {
            const JobProgress& p = host.progress[i];
            QVERIFY2(p.etaS <= lastEta + 1e-9,
                     qPrintable(QStringLiteral("progress %1: %2 s left after %3").arg(i).arg(p.etaS).arg(lastEta)));
            lastEta = p.etaS;
            if (!host.finished[i] && host.reportsBefore[i] > 0 &&
                host.reports[host.reportsBefore[i] - 1].line < lastMove)
                QVERIFY2(p.etaS > 0, qPrintable(QStringLiteral("progress %1: 0 s left before the last move").arg(i)));
        }
        qInfo("%s: %zu moves, %zu reports, %zu progress updates, %.1f s simulated", qPrintable(job), run.moves.size(),
              tr.reports.size(), host.progress.size(), tr.samples.empty() ? 0.0 : tr.samples.back().t);
    }

private slots:
    void thesisDrawing() { runJob(kDrawingJob, kAt20x); }
    void thesisPickAndPlace() { runJob(kPickPlaceJob, kAt20x); }

    // 2 000 moves: a circle of 25 mm radius in 3 mm chords, lap after lap, at the drawing's height.
    void twoThousandMoves() {
        QTemporaryDir dir;
        const QString path = dir.filePath(QStringLiteral("moves2000.gcode"));
        QFile f(path);
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("G21\nG90\nG28\nG0 X25 Y0 Z20 F4800\n");
        const double step = 2 * std::asin(1.5 / 25.0);
        for (int i = 1; i <= 1999; ++i)
            f.write(QStringLiteral("G1 X%1 Y%2 F3000\n")
                        .arg(25 * std::cos(i * step), 0, 'f', 3)
                        .arg(25 * std::sin(i * step), 0, 'f', 3)
                        .toLatin1());
        f.close();
        runJob(path, {QStringLiteral("--fast")});
    }

    // The emergency stop (the window's Esc) in the drawing's stroke 2: the bar freezes where the
    // robot stopped, the message names that source line, and the effector stopped on that move (or
    // within one of it).
    void emergencyStopFreezesAndNamesTheLine_data() {
        QTest::addColumn<bool>("estop");
        QTest::newRow("emergency stop (Esc)") << true;
        QTest::newRow("abort (quick stop)") << false;
    }
    void emergencyStopFreezesAndNamesTheLine() {
        QFETCH(bool, estop);
        SimSession robot;
        QString error;
        QVERIFY2(robot.start(kAt20x, &error, kWithTruth), qPrintable(error));
        const QString truthPath = robot.sim.truthLogPath();
        const Run run = prepare(kDrawingJob, robot.session.profile());
        HostLog host;
        JobStreamer streamer(&robot.session);
        host.listen(this, robot.session, streamer, false);
        QSignalSpy failed(&streamer, &JobStreamer::failed);
        QSignalSpy aborted(&streamer, &JobStreamer::aborted);
        QVERIFY(streamer.runFile(kDrawingJob));
        // Stroke 2's "G1 X30 F1200" (source line 14) is being drawn, a third of it done.
        QTRY_VERIFY_WITH_TIMEOUT(streamer.progress().executingLine == 14 && host.reports.back().perMille > 300, 300000);
        if (estop)
            QVERIFY(robot.session.emergencyStop());
        else
            QVERIFY(streamer.abort());
        QSignalSpy& ended = estop ? failed : aborted;
        QVERIFY(ended.wait(10000) || ended.count() == 1);
        const QString message = ended.at(0).at(0).toString();
        const JobProgress frozen = streamer.progress();
        QVERIFY2(frozen.executingLine == 14 || frozen.executingLine == 15, qPrintable(message));
        QVERIFY2(message.contains(QStringLiteral("stopped in source line %1 ").arg(frozen.executingLine)),
                 qPrintable(message));
        const std::size_t progressAtEnd = host.progress.size();
        QTest::qWait(1500);
        QCOMPARE(host.progress.size(), progressAtEnd); // frozen
        QVERIFY(frozen.fraction() < 1.0);
        // The firmware's stop report, and where the effector came to rest.
        const Truth tr = Truth::read(truthPath);
        const auto stop = std::find_if(tr.reports.begin(), tr.reports.end(), [&](const SimReport& r) {
            return r.r.event == (estop ? ExecReport::Event::Alarm : ExecReport::Event::Stopped);
        });
        QVERIFY(stop != tr.reports.end());
        QCOMPARE(stop->r.line, host.reports.back().line);
        const std::vector<int> truth = trueMoves(tr, run.moves);
        QVERIFY(!truth.empty());
        const int reportedMove = run.moveOfCommand[std::size_t(stop->r.line - 1)];
        QVERIFY2(std::abs(truth.back() - reportedMove) <= 1,
                 qPrintable(QStringLiteral("stopped on move %1, reported %2 (%3)")
                                .arg(truth.back())
                                .arg(reportedMove)
                                .arg(message)));
        const QString why = checkRun(run, tr, host, 0);
        QVERIFY2(why.isEmpty(), qPrintable(why));
    }

    // deltactl run: its progress lines count up with the robot's reports (each names a source line
    // the robot reported executing), and Ctrl-C (SIGINT) in stroke 2's G1 X30 (source line 14)
    // ends with a message naming the line the robot reported stopping in.
    void deltactlRunShowsTheRobotsLine() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start(kAt20x, &error, kWithTruth), qPrintable(error));
        const QString truthPath = sim.truthLogPath();
        const std::vector<Command> commands =
            wireCommands(kDrawingJob, homePositionMm(RobotProfile::thesisPrototype()));
        const auto sourceOf = [&](quint64 j) {
            return j >= 1 && j <= commands.size() ? commands[j - 1].sourceLine : 0;
        };
        DeltactlProcess deltactl(sim.dirPath()); // deltactl's job records: this test's own
        QProcess& ctl = deltactl.process;
        ctl.setProcessChannelMode(QProcess::MergedChannels);
        deltactl.start({QStringLiteral("run"), QStringLiteral("--port"), sim.linkPath(), kDrawingJob});
        QVERIFY(ctl.waitForStarted(5000));
        QTRY_VERIFY_WITH_TIMEOUT(
            [&] {
                const Truth tr = Truth::read(truthPath);
                return !tr.reports.empty() && sourceOf(tr.reports.back().r.line) == 14 &&
                       tr.reports.back().r.perMille > 300;
            }(),
            300000);
        ::kill(pid_t(ctl.processId()), SIGINT);
        QVERIFY(ctl.waitForFinished(60000));
        const QString output = QString::fromLocal8Bit(ctl.readAll());
        QCOMPARE(ctl.exitCode(), 128 + SIGINT);
        const Truth tr = Truth::read(truthPath);
        const auto stop = std::find_if(tr.reports.begin(), tr.reports.end(),
                                       [](const SimReport& r) { return r.r.event == ExecReport::Event::Stopped; });
        QVERIFY2(stop != tr.reports.end(), qPrintable(output));
        QVERIFY2(output.contains(QStringLiteral("stopped in source line %1 ").arg(sourceOf(stop->r.line))),
                 qPrintable(output));
        // The progress lines: "<pct> % line <n>/<total> eta <s> s", counting up, each line one the robot reported.
        QList<quint64> reportedLines;
        for (const SimReport& r : tr.reports)
            reportedLines << sourceOf(r.r.line);
        const QRegularExpression progress(QStringLiteral("^([0-9.]+) % line ([0-9]+)/([0-9]+) eta"));
        double lastPct = -1;
        quint64 lastLine = 0;
        int seen = 0;
        for (const QString& l : output.split(QLatin1Char('\n'))) {
            const QRegularExpressionMatch m = progress.match(l.trimmed());
            if (!m.hasMatch())
                continue;
            ++seen;
            const double pct = m.captured(1).toDouble();
            const quint64 line = m.captured(2).toULongLong();
            QVERIFY2(pct >= lastPct && line >= lastLine, qPrintable(l));
            QVERIFY2(reportedLines.contains(line), qPrintable(l));
            lastPct = pct;
            lastLine = line;
        }
        QVERIFY2(seen >= 3, qPrintable(output));
    }
};

QTEST_GUILESS_MAIN(TstExecProgressE2e)
#include "tst_exec_progress_e2e.moc"
