// Motion waits on the simulated plant: M400, and commands waiting for the motion to be done (M1104,
// G4), end within a bound from what they wait for,
// also when a runner hunts outside the tolerance T on its friction and never settles.
//
// The bound (firmware.cpp, settleOverdue): the motion's own time, then S (M1106) + 3 s from the
// set points standing. A healthy plant settles well within it (the slowest settle is printed);
// a runner whose break-away friction is far above its kinetic one (B: 250 N against 12 N) slips
// past its set point at every break-away, 6-7 counts either side (T 3), moving every few hundred
// ms, so neither "within T for S" nor "all encoders still for 1 s" ever comes: the wait ends with
// an error that names the wait and the runner, the set points stay where they stood, and the
// firmware goes on answering.
#include <QtTest>

#include <cmath>
#include <string>
#include <vector>

#include "firmware/core/firmware.h"
#include "firmware/sim/simulated_robot.h"

using delta::sim::SimConfig;
using delta::sim::SimulatedRobot;

namespace {

bool contains(const std::string& s, const std::string& what) {
    return s.find(what) != std::string::npos;
}

// A host on the robot's serial line in simulated time; notes the last time a set point moved.
struct Host {
    SimulatedRobot robot;
    std::string out;
    double setpointsMovedS = 0;
    float last[3] = {0, 0, 0};

    explicit Host(const SimConfig& config) : robot(config) { step(); }
    void step() {
        robot.advance(0.001);
        out += robot.readAll();
        for (int c = 0; c < 3; ++c) {
            if (robot.firmware().setpoint(c) != last[c]) {
                last[c] = robot.firmware().setpoint(c);
                setpointsMovedS = robot.timeS();
            }
        }
    }
    // Sends a line; runs until its ok (or limitS); what it printed.
    std::string command(const std::string& line, double limitS = 30) {
        const size_t from = out.size();
        robot.write(line + "\n");
        const double start = robot.timeS();
        while (robot.timeS() - start < limitS) {
            step();
            const size_t ok = out.find("ok", from);
            if (ok != std::string::npos && (ok == from || out[ok - 1] == '\n'))
                break;
        }
        return out.substr(from);
    }
};

SimConfig huntingB() {
    SimConfig config;
    config.params.column[1].runnerStaticN = 250.0;
    config.params.column[1].runnerCoulombN = 12.0;
    return config;
}

constexpr double kAllowanceS = 3.0; // firmware.cpp, kSettleAllowanceMs

} // namespace

class TstPlantSettle : public QObject {
    Q_OBJECT

private slots:
    // A healthy plant (the thesis prototype) settles within the bound after every small move, at
    // the default T 3 and at T 1: M400 answers ok without an error. The slowest settle (from the
    // set points' stop to the ok) is what kSettleAllowanceMs is chosen above.
    void healthyPlantSettlesWithinTheBound_data() {
        QTest::addColumn<int>("tolerance");
        QTest::newRow("T3") << 3;
        QTest::newRow("T1") << 1;
    }
    void healthyPlantSettlesWithinTheBound() {
        QFETCH(int, tolerance);
        Host h{SimConfig{}};
        QVERIFY(contains(h.command("G28", 180), "ok"));
        QVERIFY(contains(h.command("M1106 T" + std::to_string(tolerance)), "ok"));
        QVERIFY(contains(h.command("G1 X0 Y0 Z100 F600"), "ok"));
        QVERIFY(contains(h.command("M400", 120), "ok"));
        double slowest = 0;
        for (const char* z : {"101", "103", "99", "110", "100.5", "100", "102", "98"}) {
            QVERIFY(contains(h.command(std::string("G1 X10 Y5 Z") + z + " F300"), "ok"));
            const std::string r = h.command("M400");
            QVERIFY2(contains(r, "ok") && !contains(r, "Error"), r.c_str());
            slowest = std::max(slowest, h.robot.timeS() - h.setpointsMovedS);
        }
        qInfo("T%d: slowest settle %.2f s (bound S 0.1 s + %.1f s)", tolerance, slowest, kAllowanceS);
        QVERIFY(slowest < 0.1 + kAllowanceS);
    }

    // M400 with runner B hunting outside T: an error naming M400 and B at S + 3 s after the set
    // points stood, then ok; the plant's runner B is truly outside T; the next command is answered.
    void m400EndsWhenARunnerHuntsOutsideTolerance() {
        Host h{huntingB()};
        QVERIFY(contains(h.command("G28", 180), "ok"));
        QVERIFY(contains(h.command("G1 X0 Y0 Z100 F600"), "ok"));
        h.command("M400", 120); // the long move down (it may end as the short ones below)
        QVERIFY(contains(h.command("G1 X10 Y5 Z101 F300"), "ok"));
        const std::string r = h.command("M400", 60);
        QVERIFY2(contains(r, "Error:M400: not settled: runner B "), r.c_str());
        QVERIFY2(contains(r, " counts from its set point (T 3) "), r.c_str());
        QVERIFY2(contains(r, "\nok"), r.c_str());
        const double waitedS = h.robot.timeS() - h.setpointsMovedS;
        qInfo("%s (%.2f s after the set points stood)", r.substr(r.find("Error")).c_str(), waitedS);
        QVERIFY2(waitedS > 0.1 + kAllowanceS && waitedS < 0.1 + kAllowanceS + 0.05,
                 qPrintable(QString::number(waitedS)));
        // The truth: B's runner is where the error says, outside T of its set point.
        const auto& fw = h.robot.firmware();
        const double offCounts = h.robot.runnerDropMm(1) * fw.settings().column[1].countsPerMm - fw.setpoint(1);
        QVERIFY2(std::abs(fw.setpoint(1) - fw.position(1)) > 3, qPrintable(QString::number(offCounts)));
        QVERIFY(fw.alarm() == delta::portable::protocol::Alarm::None);
        QVERIFY(contains(h.command("M114"), "ok"));
        // It hunts on: a second M400 ends at once with the same answer (the set points still stand).
        const std::string again = h.command("M400", 1);
        QVERIFY2(contains(again, "Error:M400: not settled: runner B "), again.c_str());
    }

    // A command that waits for the motion before it to be done (M1104, G4) while B hunts: refused
    // once the set points have stood longer than the bound, with the same error naming it and B,
    // and not run; the firmware answers the next line. (Before the bound this waited for ever.)
    void waitingCommandIsRefusedWhenARunnerHunts_data() {
        QTest::addColumn<QString>("line");
        QTest::newRow("M1104") << "M1104 C0 D2";
        QTest::newRow("G4") << "G4 P10";
    }
    void waitingCommandIsRefusedWhenARunnerHunts() {
        QFETCH(QString, line);
        Host h{huntingB()};
        QVERIFY(contains(h.command("G28", 180), "ok"));
        QVERIFY(contains(h.command("G1 X0 Y0 Z100 F600"), "ok"));
        const auto& fw = h.robot.firmware();
        std::vector<std::string> executed;
        h.robot.setExecutedLineHandler([&](const std::string& l) { executed.push_back(l); });
        const std::string r = h.command(line.toStdString(), 120);
        const std::string name = line.toStdString().substr(0, line.indexOf(' '));
        QVERIFY2(contains(r, "Error:" + name + ": not settled: runner B ") && contains(r, "\nok"), r.c_str());
        const double waitedS = h.robot.timeS() - h.setpointsMovedS;
        qInfo("%s (%.2f s after the set points stood)", r.substr(r.find("Error")).c_str(), waitedS);
        QVERIFY2(waitedS > 0.1 + kAllowanceS && waitedS < 0.1 + kAllowanceS + 0.05,
                 qPrintable(QString::number(waitedS)));
        QVERIFY(fw.mode() == delta::fw::Firmware::Mode::Run);
        QVERIFY(contains(h.command("M114"), "ok"));
        QCOMPARE(executed, std::vector<std::string>{"M114"}); // the refused line did not run
    }
};

QTEST_GUILESS_MAIN(TstPlantSettle)
#include "tst_plant_settle.moc"
