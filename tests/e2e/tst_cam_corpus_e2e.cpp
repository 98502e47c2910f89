// End-to-end: the CAM corpus (tests/data/cam, five files as other tools write them) run as written on deltasim over a
// real pty, RobotSession and JobStreamer: each runs to its end, the firmware's executed-line log holds exactly the
// canonical lines (the tool mapping's M280 / Z moves among them), nothing after M2/M30, and the robot ends where the
// file's last move (with the offsets) put it. Then the property test: random CAM-like files; every one the check
// passes runs on deltasim without a refusal (M1107 halt on refusal is armed by the streamer: a refusal fails the job).
#include "../data/cam/cam_corpus.h"
#include "sim_session.h"

#include "core/program/job_check.h"
#include "core/program/program_validation.h"
#include "device/job_streamer.h"
#include "device/robot_session.h"

#include <QFile>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QTest>

#include <random>

using namespace delta;
using namespace delta::device;

namespace {

const QStringList kFastInstant{QStringLiteral("--fast"), QStringLiteral("--instant")};

QStringList withoutJobCount(QStringList lines) {
    lines.removeIf([](const QString& l) { return l.startsWith(QLatin1String("M1108")); });
    return lines;
}

QByteArray corpusText(const char* name) {
    QFile f(QStringLiteral(DELTA_CAM_CORPUS_DIR "/") + QLatin1String(name));
    if (!f.open(QIODevice::ReadOnly))
        qFatal("cannot read %s", name);
    return f.readAll();
}

CamOptions corpusOptions(const cam_corpus::File& file) {
    CamOptions o;
    std::string error;
    if (!ToolMapping::parse(file.tool, o.tool, error))
        qFatal("%s", error.c_str());
    if (file.paperZMm > 0)
        o.paperZMm = file.paperZMm;
    return o;
}

// The wire lines of `job` from `start` (the streamer's own pass, JobParse), and where the last move leaves the
// effector.
QStringList wireLines(const QByteArray& job, const CamOptions& options, const Eigen::Vector3d& start,
                      Eigen::Vector3d* endMm = nullptr) {
    const RobotProfile profile = RobotProfile::thesisPrototype();
    JobCheckModel model;
    model.cam = options;
    JobParse parse(profile, start, model);
    QStringList out;
    for (const QByteArray& line : job.split('\n'))
        for (const std::string& c : parse.line(line.toStdString(), false).commands)
            out << QString::fromStdString(c);
    if (endMm)
        *endMm = parse.cam().positionMm();
    return out;
}

// Runs `job` on the session to its end (an M0/M1 pause resumed at once); false with why otherwise.
bool runToEnd(SimSession& robot, const QByteArray& job, const QString& name, const CamOptions& options, QString* why) {
    JobStreamer streamer(&robot.session);
    JobModel model;
    model.cam = options;
    streamer.setModel(model);
    QObject::connect(&streamer, &JobStreamer::paused, &streamer, [&streamer] { (void)streamer.resume(); });
    QSignalSpy done(&streamer, &JobStreamer::finished);
    QSignalSpy failed(&streamer, &JobStreamer::failed);
    const Result r = streamer.runText(job, name);
    if (!r) {
        *why = r.message();
        return false;
    }
    if (!QTest::qWaitFor([&] { return done.count() + failed.count() > 0; }, 120000)) {
        *why = QStringLiteral("%1: no end within 120 s (state %2)").arg(name).arg(int(streamer.state()));
        return false;
    }
    if (!failed.isEmpty()) {
        *why = name + QStringLiteral(": ") + streamer.failure();
        return false;
    }
    return true;
}

// Moves to (0, 0, kStartZMm), where each corpus job starts, and waits until the robot is there.
bool toStart(SimSession& robot, QString* why) {
    if (Result r = robot.session.moveTo(0, 0, cam_corpus::kStartZMm, 50); !r) {
        *why = r.message();
        return false;
    }
    return settled(robot.session, 20000);
}

// ---- the property test's generator ----------------------------------------------------------------

// A random CAM-like line: words of several groups, modal motion, offsets, ignored codes, some wrong on purpose.
std::string randomLine(std::mt19937& rng) {
    auto pick = [&rng](int n) { return int(rng() % unsigned(n)); };
    auto num = [&](double lo, double hi) {
        const double v = lo + (hi - lo) * double(rng() % 10001) / 10000.0;
        char buf[32];
        std::snprintf(buf, sizeof buf, pick(3) == 0 ? "%.3f" : "%.1f", v);
        return std::string(buf);
    };
    static const char* const kWords[] = {"G17",   "G21", "G90", "G91", "G94",     "G40",    "G49",
                                         "G80",   "G64", "G61", "M8",  "M9",      "M3",     "M5",
                                         "T1 M6", "G54", "G18", "G20", "M110 N0", "M117 hi"};
    std::string line;
    const int shape = pick(10);
    if (shape <= 4) { // a move, with settings before it now and then
        if (pick(3) == 0)
            line += std::string(kWords[pick(12)]) + " ";
        const int g = pick(6);
        line += g == 0 ? "G0" : g == 1 ? "G1" : g == 2 ? "" : g == 3 ? "G2" : "G1";
        line += " X" + num(-40, 40) + " Y" + num(-40, 40);
        if (pick(2) == 0)
            line += " Z" + num(-5, 25);
        if (g == 3)
            line += " R" + num(10, 60);
        if (pick(3) == 0)
            line += " F" + num(-50, 3000);
    } else if (shape == 5) {
        line = kWords[pick(int(std::size(kWords)))];
    } else if (shape == 6) {
        line = pick(2) ? "F" + num(50, 2000) : "S" + num(0, 1000);
    } else if (shape == 7) {
        line = pick(2) ? "G92 Z" + num(-10, 10) : "G4 P" + num(0, 200);
    } else if (shape == 8) {
        line = pick(2) ? "g1 x " + num(-30, 30) + " f 600" : "M280 P0 S" + num(-20, 200);
    } else {
        line = pick(2) ? "G1 X1 Q3" : "G0 Z  " + num(0, 20);
    }
    return line;
}

} // namespace

class TstCamCorpusE2e : public QObject {
    Q_OBJECT
private slots:
    void corpusRunsToTheEnd() {
        SimSession robot;
        QString error;
        QVERIFY2(robot.startHomed(kFastInstant, &error), qPrintable(error));
        std::size_t sourceLines = 0, wire = 0;
        for (const cam_corpus::File& file : cam_corpus::kFiles) {
            QVERIFY2(toStart(robot, &error), qPrintable(QLatin1String(file.name) + ": " + error));
            const RobotPosition& p = robot.session.position();
            const Eigen::Vector3d start(p.xMm, p.yMm, p.zMm);
            const QByteArray job = corpusText(file.name);
            const CamOptions options = corpusOptions(file);
            Eigen::Vector3d endMm;
            const QStringList expected = wireLines(job, options, start, &endMm);
            const qsizetype before = robot.sim.executedLines().size();
            QVERIFY2(runToEnd(robot, job, QLatin1String(file.name), options, &error), qPrintable(error));
            QVERIFY(settled(robot.session, 20000));
            QTRY_VERIFY_WITH_TIMEOUT(robot.sim.executedLines().size() >= before + expected.size() + 3, 5000);
            QStringList ran = withoutJobCount(robot.sim.executedLines().mid(before));
            // Around the job's lines: halt on refusal armed before, M400 and disarming after (the streamer's).
            QCOMPARE(ran.first(), QStringLiteral("M1107 S1"));
            ran.removeFirst();
            while (!ran.isEmpty() && ran.last() != QLatin1String("M1107 S0"))
                ran.removeLast(); // the session's own queries after the job
            QVERIFY(ran.size() >= 2);
            ran.removeLast();
            QCOMPARE(ran.last(), QStringLiteral("M400"));
            ran.removeLast();
            ran.removeIf([](const QString& l) { return l == QLatin1String("M114"); }); // the session's position polls
            QCOMPARE(ran, expected);
            // The robot's own report: where the file's last move (offsets applied) is.
            QVERIFY(robot.session.requestPosition());
            QVERIFY(settled(robot.session, 10000));
            const RobotPosition& q = robot.session.position();
            QVERIFY2((Eigen::Vector3d(q.xMm, q.yMm, q.zMm) - endMm).norm() < 0.05,
                     qPrintable(QStringLiteral("%1: at (%2, %3, %4), the file's end (%5, %6, %7)")
                                    .arg(QLatin1String(file.name))
                                    .arg(q.xMm)
                                    .arg(q.yMm)
                                    .arg(q.zMm)
                                    .arg(endMm.x())
                                    .arg(endMm.y())
                                    .arg(endMm.z())));
            sourceLines += std::size_t(job.count('\n'));
            wire += std::size_t(expected.size());
            qInfo("%s: %d wire lines executed, e.g. the mapping's: %s", file.name, int(expected.size()),
                  qPrintable(expected.filter(QRegularExpression(QStringLiteral("^M280|^G1 Z"))).mid(0, 3).join(", ")));
        }
        // The line after pause_message.gcode's M30 never ran.
        QVERIFY(!robot.sim.executedLines().contains(QStringLiteral("G1 X50 Y50")));
        qInfo("corpus: %zu source lines, %zu wire lines executed, no refusal", sourceLines, wire);
    }

    // Random CAM-like files (seeded). Each is checked; the lines it refuses must name a reason, and are dropped (the
    // check again, until it passes); what it then passes runs to its end on deltasim: a refusal there would fail the
    // job (the streamer arms M1107 halt on refusal) and the executed lines are the wire lines.
    void whatTheCheckPassesTheRobotRuns() {
        SimSession robot;
        QString error;
        QVERIFY2(robot.startHomed(kFastInstant, &error), qPrintable(error));
        const RobotProfile profile = RobotProfile::thesisPrototype();
        constexpr unsigned kSeed = 20261218;
        std::mt19937 rng(kSeed);
        constexpr int kFiles = 30, kLinesPerFile = 40;
        CamOptions options;
        options.paperZMm = 240;
        std::uint64_t generated = 0, refusedLines = 0, ranLines = 0, wireLinesRun = 0;
        for (int f = 0; f < kFiles; ++f) {
            QVERIFY2(toStart(robot, &error), qPrintable(error));
            std::vector<std::string> lines{"G21 G90", "G1 F600"};
            for (int i = 0; i < kLinesPerFile; ++i)
                lines.push_back(randomLine(rng));
            generated += lines.size();
            const RobotPosition& p = robot.session.position();
            const Eigen::Vector3d start(p.xMm, p.yMm, p.zMm);
            std::string job;
            for (int round = 0; round < 50; ++round) {
                job.clear();
                for (const std::string& l : lines)
                    job += l + "\n";
                JobTextLines source(job, "random.gcode");
                JobCheckModel model;
                model.cam = options;
                const JobCheckResult c = checkJob(source, profile, start, model);
                if (c.ok())
                    break;
                QVERIFY2(c.fatal.empty(), c.fatal.c_str());
                std::vector<bool> drop(lines.size(), false);
                for (const JobLineProblem& problem : c.problems) {
                    QVERIFY2(problem.line > 0 && problem.line <= lines.size() && !problem.reason.empty(),
                             problem.toString().c_str());
                    drop[problem.line - 1] = true;
                    ++refusedLines;
                }
                std::vector<std::string> kept;
                for (std::size_t i = 0; i < lines.size(); ++i)
                    if (!drop[i])
                        kept.push_back(lines[i]);
                lines.swap(kept);
            }
            const QByteArray bytes = QByteArray::fromStdString(job);
            const QStringList expected = wireLines(bytes, options, start);
            const qsizetype before = robot.sim.executedLines().size();
            QVERIFY2(runToEnd(robot, bytes, QStringLiteral("random %1").arg(f), options, &error),
                     qPrintable(error + QStringLiteral("\n") + QString::fromStdString(job)));
            QVERIFY(settled(robot.session, 20000));
            QStringList ran = withoutJobCount(robot.sim.executedLines().mid(before));
            ran.removeIf(
                [](const QString& l) { return l == QLatin1String("M114") || l.startsWith(QLatin1String("M1107")); });
            for (const QString& l : expected)
                QVERIFY2(ran.contains(l), qPrintable(QStringLiteral("random %1: '%2' did not run").arg(f).arg(l)));
            ranLines += lines.size();
            wireLinesRun += std::uint64_t(expected.size());
        }
        qInfo("property test (seed %u): %llu random CAM-like lines generated in %d files; %llu refused by the check, "
              "each with its reason; %llu passed and ran on deltasim as %llu wire lines without a refusal",
              kSeed, static_cast<unsigned long long>(generated), kFiles, static_cast<unsigned long long>(refusedLines),
              static_cast<unsigned long long>(ranLines), static_cast<unsigned long long>(wireLinesRun));
        QVERIFY(refusedLines > 0 && ranLines > generated / 2); // both sides exercised
    }
};

QTEST_GUILESS_MAIN(TstCamCorpusE2e)
#include "tst_cam_corpus_e2e.moc"
