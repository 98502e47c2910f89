// The job check (core/program/job_check.h): every line the firmware (core/portable/command_rules.h) or the workspace
// would refuse is found before sending, with its line and why; arcs become the chords that go on the wire; the
// path, the commands and the robot's time are totalled; a file that is no G-code text is refused as a whole.
#include "core/portable/command_rules.h"
#include "core/program/command_text.h"
#include "core/program/job_check.h"
#include "core/program/program_validation.h"

#include <QtTest>

#include <cmath>
#include <string>

using namespace delta;

namespace {

JobCheckResult check(const std::string& text, const JobCheckModel& model = {},
                     const std::function<bool(std::uint64_t)>& progress = {}) {
    JobTextLines lines(text, "job.gcode");
    const RobotProfile profile = RobotProfile::thesisPrototype();
    return checkJob(lines, profile, homePositionMm(profile), model, progress);
}

const JobLineProblem* problemAt(const JobCheckResult& c, std::uint64_t line) {
    for (const JobLineProblem& p : c.problems)
        if (p.line == line)
            return &p;
    return nullptr;
}

QString text(const std::string& s) {
    return QString::fromStdString(s);
}

// Limits of the shape the firmware reports (M1105, M665): enough for a plan.
MachineMotion someMotion() {
    MachineMotion m;
    m.limits = {100, 1000, 0.05f, 200};
    m.geometry = RobotProfile::thesisPrototype().geometry<float>();
    return m;
}

} // namespace

class TstJobCheck : public QObject {
    Q_OBJECT
private slots:
    void goodJobPasses() {
        const JobCheckResult c = check("G21\nG90\nG28\nG1 X0 Y0 Z250 F600\nG4 S3600\nG4 P0\nM280 P0 S90\nM400\nM114\n");
        QVERIFY2(c.ok(), c.text().c_str());
        QCOMPARE(c.commands, std::uint64_t(9));
        QCOMPARE(c.sourceLines, std::uint64_t(9));
        QVERIFY(c.pathMm > 0);
    }

    void firmwareRefusalsAreCaughtBeforeSending() {
        // Each of these passed the check and was refused by the firmware mid-job (after G28 and
        // the first moves had run): inches, an over-long dwell, another servo. M30 and two commands
        // on one line were too: now the host ends the job at M30 (nothing after it is sent) and
        // splits such lines into the firmware's one command a line (core/program/cam_lines.h); the
        // firmware's own rules still refuse them as wire lines.
        const JobCheckResult c = check("G21\nG28\nG90\nG20\nG21\nG4 P99999999\nG4 S3601\nM280 P1 S90\n"
                                       "M30\nG90 G1 X1\nG1 X0 Y0 Z240 F600\n");
        QVERIFY(!c.ok());
        QVERIFY2(c.problemCount == 4, c.text().c_str());
        QCOMPARE(c.cam.endLine, std::uint64_t(9));
        QCOMPARE(c.cam.linesAfterEnd, std::uint64_t(2));
        QCOMPARE(text(firmwareRefusal("M30")), QStringLiteral("the firmware does not know M30"));
        QCOMPARE(text(firmwareRefusal("G90 G1 X1")), QStringLiteral("field G: not a parameter of G90 in the firmware"));
        struct Expected {
            std::uint64_t line;
            const char* reason;
        };
        for (const Expected& e :
             {Expected{4, "G20 (inches): the firmware works in millimetres only (G21)"},
              Expected{6, "field P: G4: dwell must be 0..3600 s"}, Expected{7, "field S: G4: dwell must be 0..3600 s"},
              Expected{8, "field P: M280: only servo P0 (the gripper)"}}) {
            const JobLineProblem* p = problemAt(c, e.line);
            QVERIFY2(p, qPrintable(QStringLiteral("line %1: %2").arg(e.line).arg(text(c.text()))));
            QCOMPARE(text(p->reason), QString::fromLatin1(e.reason));
        }
        QCOMPARE(text(problemAt(c, 6)->toString()),
                 QStringLiteral("line 6: 'G4 P99999999': field P: G4: dwell must be 0..3600 s"));
        // The limit is the firmware's: 3600 s passes, a millisecond more does not.
        QVERIFY(check("G4 P" + std::to_string(portable::rules::kDwellMaxMs) + "\n").ok());
        QVERIFY(!check("G4 P" + std::to_string(portable::rules::kDwellMaxMs + 1) + "\n").ok());
    }

    void movesOutsideTheWorkspaceAreNamed() {
        const JobCheckResult c = check("G90\nG1 X300 Y0 Z100 F600\nG1 X0 Y0 Z250\nM280 P0 S200\n");
        QCOMPARE(c.problemCount, std::uint64_t(2));
        const JobLineProblem* far = problemAt(c, 2);
        QVERIFY2(far, c.text().c_str());
        QVERIFY2(far->reason.rfind("(300, 0, 100) is outside the workspace: ", 0) == 0, far->reason.c_str());
        QCOMPARE(text(far->text), QStringLiteral("G1 X300 Y0 Z100 F600"));
        const JobLineProblem* grip = problemAt(c, 4);
        QVERIFY2(grip, c.text().c_str());
        QCOMPARE(text(grip->reason),
                 QStringLiteral("column 9: servo angle S must lie in 0..180 degrees")); // the parser's
        QVERIFY(!problemAt(c, 3)); // back from outside: its segment is not judged from an unreachable start
    }

    void gcodeErrorsNameTheColumn() {
        const JobCheckResult c = check("G1 X1..2\n");
        QCOMPARE(c.problemCount, std::uint64_t(1));
        QCOMPARE(text(c.problems.at(0).reason), QStringLiteral("column 5: malformed number"));
    }

    void arcsGoAsChords() {
        // A half circle of radius 20 about (0, 0) at Z 250: the firmware has no G2/G3, so the check
        // counts the chords that go instead, between a G91 and the program's G90 again.
        const RobotProfile profile = RobotProfile::thesisPrototype();
        JobCheckModel model;
        JobParse parse(profile, homePositionMm(profile), model);
        QVERIFY(parse.line("G90", true).problem.empty());
        QVERIFY(parse.line("G1 X20 Y0 Z250 F600", true).problem.empty());
        const JobParse::LineCost arc = parse.line("G3 X-20 Y0 I-20 J0", true);
        QVERIFY2(arc.problem.empty(), arc.problem.c_str());
        QVERIFY(arc.arcCommands.size() > 4);
        QCOMPARE(text(arc.arcCommands.front()), QStringLiteral("G91"));
        QCOMPARE(text(arc.arcCommands.back()), QStringLiteral("G90"));
        QVERIFY(std::abs(arc.pathMm - 20 * M_PI) < 0.1);
        // The deltas add up to the arc's end exactly (the rounding does not accumulate).
        double x = 0, y = 0;
        for (std::size_t i = 1; i + 1 < arc.arcCommands.size(); ++i) {
            const QString c = text(arc.arcCommands[i]);
            QVERIFY2(c.startsWith(QLatin1String("G1 ")), qPrintable(c));
            for (const QString& w : c.split(QLatin1Char(' '))) {
                if (w.startsWith(QLatin1Char('X')))
                    x += w.mid(1).toDouble();
                else if (w.startsWith(QLatin1Char('Y')))
                    y += w.mid(1).toDouble();
            }
        }
        QVERIFY2(std::abs(x + 40) < 1e-9 && std::abs(y) < 1e-9, qPrintable(QStringLiteral("%1 %2").arg(x).arg(y)));
        // Modal: the next line with axis words is an arc too; after G1 it is not.
        QVERIFY(!parse.line("X20 Y0 I20 J0", true).arcCommands.empty());
        QVERIFY(parse.line("G1 X0 Y0", true).arcCommands.empty());
        // In G91 the chords are not followed by G90.
        QVERIFY(parse.line("G91", true).problem.empty());
        const JobParse::LineCost relative = parse.line("G2 X10 Y0 I5 J0", true);
        QCOMPARE(text(relative.arcCommands.back()).left(2), QStringLiteral("G1"));

        const JobCheckResult c = check("G90\nG1 X20 Y0 Z250 F600\nG3 X-20 Y0 I-20 J0\n");
        QVERIFY2(c.ok(), c.text().c_str());
        QCOMPARE(c.commands, std::uint64_t(2 + arc.arcCommands.size()));
    }

    void homingAfterAnArcIsNoArc() {
        // The parser says which line was an arc: a G28 with axis words while G2 is the modal motion is a homing, and
        // goes on the wire as itself (a scanner of its own beside the parser took the X for an arc's and sent an
        // empty G91 ... G90 instead).
        const RobotProfile profile = RobotProfile::thesisPrototype();
        JobParse parse(profile, homePositionMm(profile), JobCheckModel{});
        QVERIFY(parse.line("G1 X20 Y0 Z250 F600", true).problem.empty());
        QVERIFY(!parse.line("G2 X10 Y0 I-5 J0", true).arcCommands.empty());
        const JobParse::LineCost home = parse.line("G28 X0", true);
        QVERIFY2(home.problem.empty(), home.problem.c_str());
        QVERIFY(home.arcCommands.empty());
        const JobCheckResult c = check("G90\nG1 X20 Y0 Z250 F600\nG2 X10 Y0 I-5 J0\nG28 X0\n");
        QVERIFY2(c.ok(), c.text().c_str());
        const JobCheckResult arcOnly = check("G90\nG1 X20 Y0 Z250 F600\nG2 X10 Y0 I-5 J0\n");
        QCOMPARE(c.commands, arcOnly.commands + 1); // the G28 once
    }

    void wireCommandsLoseCommentsNumbersAndChecksums() {
        QCOMPARE(text(jobCommand("N12 G1 X1 Y2*45 ; to the left")), QStringLiteral("G1 X1 Y2"));
        QCOMPARE(text(jobCommand("  (a note) M400  ")), QStringLiteral("M400"));
        QCOMPARE(text(jobCommand("; only a comment")), QString());
        QCOMPARE(text(cleanCommand("G1 (x) X1 ;y")), QStringLiteral("G1  X1"));
        // The firmware sees the command without them: the check does not refuse a framed file's line.
        QVERIFY2(check("N1 G90*17\nN2 G1 X0 Y0 Z250 F600*54\n").ok(),
                 check("N1 G90*17\nN2 G1 X0 Y0 Z250 F600*54\n").text().c_str());
    }

    void overlongLinesAreRefused() {
        JobCheckModel model;
        model.maxCommandBytes = 20;
        const JobCheckResult c =
            check("G1 X0 Y0 Z250 F600 ; a comment is not sent\nG1 X0.000 Y0.000 Z250.000\n", model);
        QCOMPARE(c.problemCount, std::uint64_t(1));
        QCOMPARE(text(c.problems.at(0).toString()),
                 QStringLiteral("line 2: 'G1 X0.000 Y0.000 Z250.000': 25 bytes without comments: longer than a wire "
                                "line allows (20)"));
    }

    void nonTextAndBinaryFiles() {
        // One such byte among at least 20 text bytes is a bad line; more are a binary file.
        const JobCheckResult one = check(std::string("G90 ; absolute coordinates\nG1 X0\xff\nG1 X0 Y0 Z250 F600\n"));
        QCOMPARE(one.problemCount, std::uint64_t(1));
        QCOMPARE(text(one.problems.at(0).toString()),
                 QStringLiteral("line 2: 'G1 X0?': non-text byte 0xff at column 6"));
        QCOMPARE(text(check(std::string("G90\nG1 X0\xff\nG1 X0 Y0 Z250 F600\n")).fatal),
                 QStringLiteral("job.gcode: not a G-code text file: binary data at line 2 (byte 0xff)"));
        QVERIFY(one.fatal.empty());
        const JobCheckResult binary = check(std::string("G90\nG1\0X0\n", 10));
        QCOMPARE(text(binary.fatal),
                 QStringLiteral("job.gcode: not a G-code text file: binary data at line 2 (byte 0x00)"));
        QCOMPARE(binary.sourceLines, std::uint64_t(2));
        QCOMPARE(text(check("; nothing\n\n").fatal), QStringLiteral("job.gcode: no commands in the file"));
        QCOMPARE(text(check("").fatal), QStringLiteral("job.gcode: no commands in the file"));
    }

    void problemsAreCountedBeyondTheStoredOnes() {
        JobCheckModel model;
        model.maxProblems = 3;
        std::string job;
        for (int i = 0; i < 10; ++i)
            job += "G18\n"; // the XZ plane: refused (M30 was, before the program end was known)
        const JobCheckResult c = check(job, model);
        QCOMPARE(c.problemCount, std::uint64_t(10));
        QCOMPARE(c.problems.size(), std::size_t(3));
        QVERIFY2(c.text().size() > 0 && c.text().rfind("... and 7 more") == c.text().size() - 14, c.text().c_str());
    }

    void progressCanCancel() {
        std::string job;
        for (std::uint64_t i = 0; i < kCheckProgressLines + 10; ++i)
            job += "G4 P0\n";
        std::uint64_t seen = 0;
        const JobCheckResult c = check(job, {}, [&](std::uint64_t lines) {
            seen = lines;
            return false;
        });
        QCOMPARE(seen, kCheckProgressLines);
        QCOMPARE(text(c.fatal), QStringLiteral("job.gcode: check cancelled at line %1").arg(kCheckProgressLines));
        const JobCheckResult all = check(job, {}, [](std::uint64_t) { return true; });
        QVERIFY2(all.ok(), all.text().c_str());
        QCOMPARE(all.sourceLines, kCheckProgressLines + 10);
    }

    void theRobotsTime() {
        JobCheckModel unknown;
        unknown.motionUnknown = "not connected";
        const JobCheckResult none = check("G90\nG1 X0 Y0 Z250 F600\n", unknown);
        QVERIFY(!none.estimateKnown && !none.time);
        QCOMPARE(text(jobTimeText(none)), QStringLiteral("time unknown: not connected"));
        QCOMPARE(text(jobTimeText(check("G90\n"))),
                 QStringLiteral("time unknown: the firmware's motion limits are not known"));

        JobCheckModel model;
        model.motion = someMotion();
        const JobCheckResult c = check("G90\nG1 X0 Y0 Z250 F600\nG28\nG1 X0 Y0 Z250 F600\nG4 S2\n", model);
        QVERIFY2(c.ok(), c.text().c_str());
        QVERIFY(c.estimateKnown && c.time);
        QCOMPARE(c.homings, std::uint64_t(1));
        QVERIFY(c.estimatedS > 2); // the dwell at least
        QVERIFY(std::abs(c.time->totalS() - c.estimatedS) < 1e-12);
        const QString t = text(jobTimeText(c));
        QVERIFY2(t.startsWith(QLatin1String("about ")) && t.endsWith(QLatin1String(" plus 1 homing (not estimated)")),
                 qPrintable(t));
    }
};

QTEST_GUILESS_MAIN(TstJobCheck)
#include "tst_job_check.moc"
