// Tests of program validation against the robot profile: whole segments, the first offending point, its line.
#include "core/kinematics/kinematics.h"
#include "core/program/gcode_parser.h"
#include "core/program/program_validation.h"

#include <QtTest>

using namespace delta;

#define QCOMPARE_STR(actual, expected) QCOMPARE(QString::fromStdString(actual), QString::fromStdString(expected))

class TstProgramValidation : public QObject {
    Q_OBJECT
private slots:
    void homeIsTopOfTravel();
    void reachableProgram();
    void middleOfSegmentLeaves();
    void everyBadMoveReported();
    void homeResetsStart();
    void gripperAndDwellRanges();
};

void TstProgramValidation::homeIsTopOfTravel() {
    const RobotProfile profile = RobotProfile::thesisPrototype();
    const Eigen::Vector3d home = homePositionMm(profile);
    const std::optional<Drops> drops = Kinematics(profile).inverse(home);
    QVERIFY(drops);
    QVERIFY((*drops - Drops::Constant(5)).cwiseAbs().maxCoeff() < 1e-6); // parked 5 mm below the switches
    const GcodeOptions o = gcodeOptionsFor(profile);
    QCOMPARE(o.startMm, home);
    QCOMPARE(o.homeMm, home);
}

void TstProgramValidation::reachableProgram() {
    const RobotProfile profile = RobotProfile::thesisPrototype();
    const GcodeParse p = parseGcode("G28\nG0 X20 Y20 Z20 F3000\nG1 Z0 F600\nG1 X-20\nG2 X20 Y20 I20 J0\nG0 Z40\n",
                                    gcodeOptionsFor(profile));
    QVERIFY2(p.ok(), p.errorText().c_str());
    const ProgramValidation v = validateProgram(p.program, profile);
    QVERIFY2(v.ok(), v.text().c_str());
    QCOMPARE(v.movesChecked, p.program.steps.size() - 1);
}

void TstProgramValidation::middleOfSegmentLeaves() {
    // Near the top the centre is out of reach (the runners would have to rise above their
    // switches), so a move across it fails in the middle although both ends are reachable.
    const RobotProfile profile = RobotProfile::thesisPrototype();
    const Kinematics k(profile);
    const Eigen::Vector3d a(30, 60, 310), b(-30, 60, 310);
    QVERIFY(k.check(a).ok());
    QVERIFY(k.check(b).ok());
    GcodeOptions o = gcodeOptionsFor(profile);
    o.startMm = a;
    const GcodeParse p = parseGcode("; across the top\nG1 X-30 Y60 Z310 F600\n", o);
    QVERIFY2(p.ok(), p.errorText().c_str());
    const ProgramValidation v = validateProgram(p.program, profile);
    QCOMPARE(v.issues.size(), std::size_t(1));
    const MoveIssue& issue = v.issues[0];
    QCOMPARE(issue.line, 2u);
    QCOMPARE(issue.stepIndex, std::size_t(1)); // after the comment
    QCOMPARE(issue.fromMm, a);
    QCOMPARE(issue.toMm, b);
    QCOMPARE(issue.reach, Reach::RunnerAboveTravel);
    QCOMPARE(issue.column, 0);
    // The first offending point is where column A's runner reaches its top: drop 0 there.
    QVERIFY(issue.firstBadPointMm.x() < 30 && issue.firstBadPointMm.x() > 0);
    const std::optional<Drops> d = k.inverse(issue.firstBadPointMm);
    QVERIFY(d && std::abs((*d)[0]) < 1e-6);
    QVERIFY2(issue.message.rfind("line 2: move to (-30, 60, 310): the segment leaves the workspace at ", 0) == 0,
             issue.message.c_str());
    QVERIFY(issue.message.find("column A") != std::string::npos);
}

void TstProgramValidation::everyBadMoveReported() {
    const RobotProfile profile = RobotProfile::thesisPrototype();
    const GcodeParse p =
        parseGcode("G28\nG0 X0 Y0 Z20 F3000\nG1 X150 F600\nG1 X0\nG1 Z-5\nG1 Z10\n", gcodeOptionsFor(profile));
    QVERIFY2(p.ok(), p.errorText().c_str());
    const ProgramValidation v = validateProgram(p.program, profile);
    // Each bad move once, in order; a move that starts outside is reported at its start.
    QCOMPARE(v.issues.size(), std::size_t(4));
    QCOMPARE(v.issues[0].line, 3u);
    QCOMPARE(v.issues[0].reach, Reach::RunnerBelowTravel);
    QCOMPARE(v.issues[0].column, 2);
    QVERIFY(v.issues[0].firstBadPointMm.x() > 0 && v.issues[0].firstBadPointMm.x() < 150);
    QCOMPARE(v.issues[1].line, 4u);
    QCOMPARE(v.issues[1].firstBadPointMm, Eigen::Vector3d(150, 0, 20));
    QCOMPARE(v.issues[1].reach, Reach::LinkCannotReach);
    QCOMPARE(v.issues[2].line, 5u);
    QCOMPARE(v.issues[2].reach, Reach::BelowBed);
    QVERIFY(std::abs(v.issues[2].firstBadPointMm.z()) < 1e-9);
    QCOMPARE(v.issues[3].line, 6u);
    QVERIFY(v.text().find("\nline 5: pen down to (0, 0, -5): the segment leaves the workspace at 80 % (0, 0, 0)") !=
            std::string::npos);
}

void TstProgramValidation::homeResetsStart() {
    const RobotProfile profile = RobotProfile::thesisPrototype();
    Program p;
    p.startMm = {150, 150, 0}; // somewhere unreachable
    p.homeMm = homePositionMm(profile);
    p.steps.push_back(Step::home(1));
    p.steps.push_back(Step::move({0, 0, 50}, 50, true, 2));
    QVERIFY2(validateProgram(p, profile).ok(), validateProgram(p, profile).text().c_str());
    p.steps.erase(p.steps.begin());
    QCOMPARE(validateProgram(p, profile).issues.size(), std::size_t(1));
}

void TstProgramValidation::gripperAndDwellRanges() {
    const RobotProfile profile = RobotProfile::thesisPrototype();
    Program p;
    p.startMm = p.homeMm = homePositionMm(profile);
    p.steps.push_back(Step::gripper(true, 0, 200));
    p.steps.push_back(Step::dwell(-1));
    const ProgramValidation v = validateProgram(p, profile);
    QCOMPARE_STR(v.text(),
                 std::string("step 1: servo angle 200 deg is outside 0..180\nstep 2: dwell of -1 s is negative\n"));
}

QTEST_GUILESS_MAIN(TstProgramValidation)
#include "tst_program_validation.moc"
