// JobTime (core/program/job_time.h) against the firmware itself: the same jobs run on the in-process simulated robot
// (delta_sim), and the time its planner takes is what JobTime predicts within 0.5 %.
#include "core/program/gcode_parser.h"
#include "core/program/job_time.h"
#include "firmware/core/firmware.h"
#include "firmware/core/settings.h"
#include "firmware/sim/simulated_robot.h"

#include <QtTest>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using delta::GcodeOptions;
using delta::GcodeParser;
using delta::JobTime;
using delta::MachineMotion;
using delta::Program;
using delta::sim::SimConfig;
using delta::sim::SimulatedRobot;

namespace {

// The firmware's limits and geometry as it holds them (what M503 reports).
MachineMotion motionOf(const delta::fw::Firmware& fw) {
    MachineMotion m;
    const delta::fw::Settings& s = fw.settings();
    m.limits = {s.maxSpeedMmPerS, s.accelMmPerS2, s.junctionDeviationMm, s.runnerMaxMmPerS};
    delta::fw::settingsGeometry(s, m.geometry);
    m.plannerSlots = delta::fw::Planner::kSlots;
    // The instant plant is on its set points at every tick: settled all along, no wait after the
    // moves (a real plant waits at least M1106 S; the e2e test measures that one).
    m.settleS = 0;
    return m;
}

size_t countOks(const std::string& out) {
    size_t n = 0;
    for (size_t p = out.find("ok"); p != std::string::npos; p = out.find("\nok", p + 1))
        ++n;
    return n;
}

struct Run {
    double robotS = 0;    // from the first line written to the last change of the commanded point
    double estimateS = 0; // JobTime
    double uncappedS = 0; // JobTime without the runner-speed cap
    std::uint64_t moves = 0;
};

// The wire form of a parsed job: every move as an absolute G1/G0 (arcs as their chords), dwells, the gripper.
std::vector<std::string> wireLines(const Program& p) {
    std::vector<std::string> out;
    char buf[160];
    for (const delta::Step& s : p.steps) {
        if (s.isMove()) {
            std::snprintf(buf, sizeof buf, "%s X%.4f Y%.4f Z%.4f F%.1f", s.rapid ? "G0" : "G1", s.target.x(),
                          s.target.y(), s.target.z(), s.feedMmPerS > 0 ? s.feedMmPerS * 60 : 600.0);
            out.emplace_back(buf);
        } else if (s.kind == delta::StepKind::Dwell) {
            std::snprintf(buf, sizeof buf, "G4 P%d", int(std::lround(s.dwellS * 1000)));
            out.emplace_back(buf);
        } else if (s.kind == delta::StepKind::GripperClose || s.kind == delta::StepKind::GripperOpen) {
            std::snprintf(buf, sizeof buf, "M280 P%d S%.1f", int(s.servo), s.angleDeg);
            out.emplace_back(buf);
        }
    }
    return out;
}

// Homes the simulated robot, parses `gcode` from where it stands, runs its wire lines keeping
// the firmware's buffers full, and estimates the same steps with JobTime.
Run runJob(const std::string& gcode) {
    SimConfig config;
    config.instantMotion = true; // the runners are on the set points: the time is the planner's
    SimulatedRobot robot(config);
    std::string out;
    robot.advance(0.05);
    robot.write("G28\n");
    for (int i = 0; i < 200000 && countOks(out) < 1; ++i) {
        robot.advance(0.001);
        out += robot.readAll();
    }
    if (!robot.firmware().homed())
        qFatal("the simulated robot did not home: %s", out.c_str());
    const Eigen::Vector3d home(robot.firmware().commanded(0), robot.firmware().commanded(1),
                               robot.firmware().commanded(2));

    GcodeOptions o;
    o.startMm = home;
    o.homeMm = home;
    o.keepComments = false;
    GcodeParser parser(o);
    parser.feed(gcode);
    parser.finish();
    if (parser.errorCount() > 0)
        qFatal("job does not parse: %s", parser.errors().front().toString().c_str());
    const Program program = parser.drain();

    Run r;
    JobTime time(motionOf(robot.firmware()), home, home);
    for (const delta::Step& s : program.steps)
        time.add(s);
    time.finish();
    r.estimateS = time.totalS();
    r.moves = time.moves();
    MachineMotion free = motionOf(robot.firmware());
    free.limits.runnerMaxMmPerS = 1e6f;
    JobTime uncapped(free, home, home);
    for (const delta::Step& s : program.steps)
        uncapped.add(s);
    uncapped.finish();
    r.uncappedS = uncapped.totalS();

    const std::vector<std::string> lines = wireLines(program);
    const size_t oksBefore = countOks(out);
    size_t sent = 0;
    double first = robot.timeS(), last = -1; // from the first line written: the hold-back counts
    double prev[3] = {home.x(), home.y(), home.z()};
    constexpr size_t kInFlight = 12; // beyond the command buffer: the host never lets it run dry
    for (int guard = 0; guard < 4000000; ++guard) {
        const size_t done = countOks(out) - oksBefore;
        while (sent < lines.size() && sent - done < kInFlight)
            robot.write(lines[sent++] + "\n");
        robot.advance(0.001);
        out += robot.readAll();
        bool changed = false;
        for (int i = 0; i < 3; ++i) {
            const double c = robot.firmware().commanded(uint8_t(i));
            changed = changed || c != prev[i];
            prev[i] = c;
        }
        if (changed)
            last = robot.timeS();
        if (sent == lines.size() && countOks(out) - oksBefore == lines.size() && robot.firmware().motionDone())
            break;
    }
    if (out.find("Error") != std::string::npos)
        qFatal("the firmware refused a line: %s", out.c_str());
    r.robotS = last - first;
    return r;
}

void expectAgreement(const Run& r, const char* what) {
    qInfo("%s: %llu moves, firmware %.3f s, JobTime %.3f s (%+.3f %%)", what, (unsigned long long)r.moves, r.robotS,
          r.estimateS, 100.0 * (r.estimateS - r.robotS) / r.robotS);
    QVERIFY2(r.robotS > 1.0, what);
    QVERIFY2(std::abs(r.estimateS - r.robotS) <= 0.005 * r.robotS, what);
}

} // namespace

class TstJobTime : public QObject {
    Q_OBJECT

private slots:
    void corners();
    void shortSegments();
    void arcs();
    void runnerSpeedCap();
    void dwellsDrainTheQueue();
    void gripperWaitsForTheMoves();
    void remainingFromALine();
    void homingIsNotEstimated();
    void settleAfterMovesOnly();
    void invalidLimitsAreNamed();
};

// A square and a zigzag: 90° and sharp corners, junction speeds well below V.
void TstJobTime::corners() {
    std::string g = "G90\nG1 Z180 F600\n";
    for (int k = 0; k < 3; ++k)
        g += "G1 X20 Y0 F300\nG1 X20 Y20\nG1 X0 Y20\nG1 X0 Y0\n";
    for (int k = 0; k < 10; ++k)
        g += k % 2 ? "G1 X" + std::to_string(2 * k) + " Y0\n" : "G1 X" + std::to_string(2 * k) + " Y6\n";
    expectAgreement(runJob(g), "corners");
}

// 300 segments of 0.25 mm: the queue's look-ahead (8 moves = 2 mm) limits the speed, not V.
void TstJobTime::shortSegments() {
    std::string g = "G90\nG1 Z180 F600\n";
    char buf[96];
    for (int k = 1; k <= 300; ++k) {
        const double a = 0.004 * k;
        std::snprintf(buf, sizeof buf, "G1 X%.4f Y%.4f F360\n", 0.25 * k * std::cos(a), 0.25 * k * std::sin(a));
        g += buf;
    }
    expectAgreement(runJob(g), "short segments");
}

// G2/G3 go to the firmware as the parser's chords.
void TstJobTime::arcs() {
    const std::string g = "G90\nG1 Z180 X10 Y0 F600\nG2 X-10 Y0 I-10 J0 F240\nG3 X10 Y0 I10 J0\n"
                          "G2 X10 Y0 I-5 J0\nG1 X0 Y0\n";
    expectAgreement(runJob(g), "arcs");
}

// A move up and outwards turns a runner faster than the effector moves: R caps it (the same job
// planned without the cap is over 10 % shorter).
void TstJobTime::runnerSpeedCap() {
    const std::string g = "G90\nG1 Z170 F600\nG1 Y20 Z190 F360\nG1 Y-20 Z170\nG1 X30 Z200\nG0 X-30 Z170\n"
                          "G1 X0 Y0 Z200\n";
    const Run r = runJob(g);
    expectAgreement(r, "runner speed");
    QVERIFY(r.uncappedS < 0.9 * r.estimateS);
}

// A dwell waits for the moves before it (they come to rest), a short run waits for the hold-back.
void TstJobTime::dwellsDrainTheQueue() {
    const std::string g = "G90\nG1 Z180 F600\nG1 X10\nG4 P500\nG1 Y10\nG1 X0\nG4 S1\nG1 Y0\nG1 X5 Y5\nG1 X0 Y0\n";
    const Run r = runJob(g);
    expectAgreement(r, "dwells");
}

// The gripper (M280) waits for the moves before it to end, as a dwell does; the thesis' grip per point.
void TstJobTime::gripperWaitsForTheMoves() {
    const std::string g = "G90\nG1 Z180 F600\nG1 X10\nM280 P0 S100\nG1 Y10\nG1 X0\nM280 P0 S40\nG1 Y0\nG1 X5 Y5\n";
    const Run r = runJob(g);
    expectAgreement(r, "gripper");
}

void TstJobTime::remainingFromALine() {
    MachineMotion m;
    m.limits = {6, 50, 0.05f, 100};
    for (auto& c : m.geometry.column)
        c.linkMm = 230;
    m.geometry.column[0].axisY = 150;
    m.geometry.column[1].axisX = 135;
    m.geometry.column[2].axisX = -130;
    const Eigen::Vector3d start(0, 0, 200);
    JobTime t(m, start, start);
    t.move({60, 0, 200}, false, 6, 3); // 10 s at 6 mm/s, 0.12 s more for the ramps
    t.dwell(2.0, 5);
    t.move({0, 0, 200}, false, 6, 7);
    t.finish();
    const double leg = 60.0 / 6.0 + 6.0 / 50.0;
    QVERIFY(std::abs(t.totalS() - (2 * leg + 2.0 + 0.021)) < 1e-3); // a short run: the hold-back, once
    QCOMPARE(t.remainingS(1), t.totalS());
    QVERIFY(std::abs(t.remainingS(4) - (leg + 2.0)) < 1e-3); // line 4 takes no time: from line 5
    QVERIFY(std::abs(t.remainingS(7) - leg) < 1e-3);
    QCOMPARE(t.remainingS(8), 0.0);
    QVERIFY(std::abs(t.lineS(3) - (leg + 0.021)) < 1e-3); // the hold-back: line 3's run waits for it
    QCOMPARE(t.lineS(4), 0.0);
    QVERIFY(std::abs(t.lineS(5) - 2.0) < 1e-3);
    QVERIFY(std::abs(t.remainingS(7, 0.5) - leg / 2) < 1e-3);
}

void TstJobTime::homingIsNotEstimated() {
    MachineMotion m;
    m.limits = {6, 50, 0.05f, 100};
    for (auto& c : m.geometry.column)
        c.linkMm = 230;
    JobTime t(m, {0, 0, 200}, {0, 0, 300});
    t.move({0, 0, 190}, false, 6, 1);
    t.home(2);
    t.move({0, 0, 290}, false, 6, 3); // from the home position
    t.finish();
    QCOMPARE(t.homings(), std::uint64_t(1));
    QVERIFY(std::abs(t.totalS() - (10.0 / 6 + 6.0 / 50 + 0.021 + 10.0 / 6 + 6.0 / 50)) < 1e-3);
}

// G4 and M400 wait for the runners to settle (M1106 S) when moves ran before them, G92 does not.
void TstJobTime::settleAfterMovesOnly() {
    MachineMotion m;
    m.limits = {6, 50, 0.05f, 100};
    m.settleS = 0.25;
    for (auto& c : m.geometry.column)
        c.linkMm = 230;
    JobTime t(m, {0, 0, 200}, {0, 0, 300});
    t.dwell(1.0, 1); // nothing moved: no settle
    t.move({0, 0, 194}, false, 6, 2);
    t.dwell(1.0, 3); // 1 s + the settle
    t.move({0, 0, 200}, false, 6, 4);
    t.waitForMotion(false); // G92: the moves end, no settle
    t.move({0, 0, 194}, false, 6, 5);
    t.waitForMotion(true); // M400
    t.finish();
    const double leg = 1.0 + 6.0 / 50 + 0.021;
    QVERIFY2(std::abs(t.totalS() - (1.0 + 3 * leg + 1.0 + 2 * 0.25)) < 1e-3, qPrintable(QString::number(t.totalS())));
}

void TstJobTime::invalidLimitsAreNamed() {
    MachineMotion m;
    m.limits = {6, 0, 0.05f, 6};
    for (auto& c : m.geometry.column)
        c.linkMm = 230;
    QCOMPARE(QString::fromStdString(m.invalid()), QStringLiteral("acceleration A"));
    m.limits.accelMmPerS2 = 50;
    QVERIFY(m.invalid().empty());
    m.limits.runnerMaxMmPerS = NAN;
    QCOMPARE(QString::fromStdString(m.invalid()), QStringLiteral("runner speed R"));
}

QTEST_APPLESS_MAIN(TstJobTime)
#include "tst_job_time.moc"
