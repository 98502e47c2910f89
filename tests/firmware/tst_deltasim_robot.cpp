// The in-process simulated robot (delta_sim): banner, serial pacing in simulated time, executed-line hook,
// instant mode, faults, reset, determinism.
#include "firmware/core/firmware.h"
#include "firmware/sim/simulated_robot.h"

#include <QtTest>

#include <QFileInfo>
#include <QTemporaryDir>

#include <cmath>
#include <string>
#include <vector>

using delta::sim::SimConfig;
using delta::sim::SimulatedRobot;

namespace {

// Advances in 1 ms steps until `text` has appeared in the output (collected into `out`), at
// most `maxS` simulated seconds; true when it appeared.
bool runUntil(SimulatedRobot& robot, std::string& out, const std::string& text, double maxS) {
    const double end = robot.timeS() + maxS;
    while (robot.timeS() < end) {
        robot.advance(0.001);
        out += robot.readAll();
        if (out.find(text) != std::string::npos)
            return true;
    }
    return false;
}

// Sends a line and waits for the ok that follows it; returns the output up to and including it.
std::string command(SimulatedRobot& robot, const std::string& line, double maxS = 5.0) {
    std::string out;
    robot.write(line + "\n");
    if (!runUntil(robot, out, "ok", maxS))
        qWarning("no ok for '%s' within %.0f s; got: %s", line.c_str(), maxS, out.c_str());
    // The ok line may still be arriving (paced): finish it.
    runUntil(robot, out, "\n", 0.05);
    while (!out.empty() && out.find('\n', out.rfind("ok")) == std::string::npos)
        runUntil(robot, out, "\n", 0.05);
    return out;
}

double field(const std::string& text, const std::string& key) {
    const auto at = text.find(key);
    if (at == std::string::npos)
        return NAN;
    return std::stod(text.substr(at + key.size()));
}

} // namespace

class TstDeltasimRobot : public QObject {
    Q_OBJECT

private slots:
    void bannerAtStart();
    void m115ListsCapabilities();
    void unpacedBytesArriveWithinASubStep();
    void pacedBytesArriveAtTheirWireTime();
    void pacedRepliesLeaveAtTheirWireTime();
    void executedLinesReachTheHook();
    void instantModeHomesAndMovesExactly();
    void brokenSwitchWireStopsHoming();
    void boardResetRestartsFirmwareAndEncoders();
    void sameInputSameBytes();
    void settingsPersistInTheSettingsFile();
    void watchdogArmsOnTheFirstKick();
};

void TstDeltasimRobot::bannerAtStart() {
    SimulatedRobot robot;
    robot.advance(0.01);
    const std::string out = robot.readAll();
    QVERIFY2(out.rfind("start\n", 0) == 0, out.c_str());
    QVERIFY2(out.find("echo:DeltaStudio firmware ") != std::string::npos, out.c_str());
    QVERIFY2(out.find("board:host protocol:1") != std::string::npos, out.c_str());
}

void TstDeltasimRobot::m115ListsCapabilities() {
    SimulatedRobot robot;
    robot.advance(0.01);
    robot.readAll();
    const std::string out = command(robot, "M115");
    QVERIFY2(out.find("FIRMWARE_NAME:DeltaStudio") != std::string::npos, out.c_str());
    QVERIFY2(out.find("(board:host)") != std::string::npos, out.c_str());
    QVERIFY2(out.find("Cap:ADVANCED_OK:1") != std::string::npos, out.c_str());
}

void TstDeltasimRobot::unpacedBytesArriveWithinASubStep() {
    SimulatedRobot robot;
    robot.advance(0.01);
    std::vector<double> executedAt;
    robot.setExecutedLineHandler([&](const std::string&) { executedAt.push_back(robot.timeS()); });
    const double sent = robot.timeS();
    robot.write("G90\n");
    robot.advance(0.005);
    QCOMPARE(executedAt.size(), size_t(1));
    QVERIFY2(executedAt[0] - sent <= 0.0002, qPrintable(QString::number(executedAt[0] - sent)));
}

void TstDeltasimRobot::pacedBytesArriveAtTheirWireTime() {
    SimConfig config;
    config.hal.baud = 9600; // 1.0417 ms a byte
    SimulatedRobot robot(config);
    robot.advance(0.5); // let the banner out
    robot.readAll();
    std::vector<double> executedAt;
    robot.setExecutedLineHandler([&](const std::string&) { executedAt.push_back(robot.timeS()); });
    const std::string line = "G4 P0 ; a comment to make the line longer\n";
    const double sent = robot.timeS();
    robot.write(line);
    const double wire = line.size() * 10.0 / 9600.0;
    robot.advance(wire - 0.002);
    QVERIFY(executedAt.empty()); // the '\n' is still on the wire
    robot.advance(0.004);
    QCOMPARE(executedAt.size(), size_t(1));
    const double took = executedAt[0] - sent;
    QVERIFY2(took >= wire && took <= wire + 0.0003, qPrintable(QString("%1 s for %2 s of wire").arg(took).arg(wire)));
}

void TstDeltasimRobot::pacedRepliesLeaveAtTheirWireTime() {
    SimConfig config;
    config.hal.baud = 19200; // 0.5208 ms a byte
    SimulatedRobot robot(config);
    robot.advance(0.5);
    robot.readAll();
    robot.write("M115\n");
    double first = -1, last = -1;
    size_t bytes = 0;
    std::string out;
    const double end = robot.timeS() + 2.0;
    while (robot.timeS() < end) {
        robot.advance(0.0001);
        const std::string got = robot.readAll();
        if (got.empty())
            continue;
        QVERIFY(got.size() == 1); // one byte at a time on a 0.52 ms wire, sampled every 0.1 ms
        if (first < 0)
            first = robot.timeS();
        last = robot.timeS();
        bytes += got.size();
        out += got;
        if (out.find("\nok") != std::string::npos && out.back() == '\n')
            break;
    }
    QVERIFY2(bytes > 150, out.c_str());
    const double expected = (bytes - 1) * 10.0 / 19200.0;
    QVERIFY2(std::fabs((last - first) - expected) < 0.0005 + 0.02 * expected,
             qPrintable(QString("%1 bytes over %2 s, wire time %3 s").arg(bytes).arg(last - first).arg(expected)));
}

void TstDeltasimRobot::executedLinesReachTheHook() {
    SimulatedRobot robot;
    std::vector<std::string> lines;
    robot.setExecutedLineHandler([&](const std::string& l) { lines.push_back(l); });
    robot.advance(0.01);
    command(robot, "M110 N0");
    // A bare line with a comment, then N1 G91 with its XOR checksum (once a host numbers its
    // lines, the firmware takes no bare ones: docs/protocol.md).
    command(robot, "G90 ; back to absolute");
    std::string numbered = "N1 G91";
    int x = 0;
    for (char c : numbered)
        x ^= static_cast<unsigned char>(c);
    command(robot, numbered + "*" + std::to_string(x));
    QVERIFY(lines.size() >= 3);
    QVERIFY2(lines[lines.size() - 2].rfind("G90", 0) == 0, lines[lines.size() - 2].c_str());
    QCOMPARE(QString::fromStdString(lines.back()), QString("G91"));
}

void TstDeltasimRobot::instantModeHomesAndMovesExactly() {
    SimConfig config;
    config.instantMotion = true;
    SimulatedRobot robot(config);
    std::vector<std::string> lines;
    robot.setExecutedLineHandler([&](const std::string& l) { lines.push_back(l); });
    robot.advance(0.01);
    robot.readAll();
    const std::string homed = command(robot, "G28", 60);
    QVERIFY2(homed.find("ok") != std::string::npos && homed.find("Error") == std::string::npos, homed.c_str());
    QVERIFY(robot.firmware().homed());
    command(robot, "G1 X0 Y0 Z100 F3000");
    const std::string done = command(robot, "M400", 60);
    QVERIFY2(done.find("ok") != std::string::npos, done.c_str());
    QVERIFY(!robot.busy());
    const std::string pos = command(robot, "M114");
    QVERIFY2(std::fabs(field(pos, "Z:") - 100.0) < 0.01, pos.c_str());
    // The true effector (FK of the plant's runners) is on the target to within a count.
    const auto e = robot.effectorMm();
    QVERIFY2(std::fabs(e.x) < 0.05 && std::fabs(e.y) < 0.05 && std::fabs(e.z - 100.0) < 0.05,
             qPrintable(QString("effector %1 %2 %3").arg(e.x).arg(e.y).arg(e.z)));
    QVERIFY(lines.size() == 4 && lines[1].rfind("G1", 0) == 0); // honest: every line went through the firmware
}

void TstDeltasimRobot::brokenSwitchWireStopsHoming() {
    SimulatedRobot robot;
    robot.advance(0.01);
    robot.faults().switchWireBroken[1] = true; // B's wire broken well before homing
    robot.advance(0.5);
    std::string out;
    robot.write("G28\n");
    QVERIFY2(runUntil(robot, out, "//action:alarm", 30), out.c_str());
    QVERIFY2(out.find("Error:ALARM:HOMING") != std::string::npos, out.c_str());
    QVERIFY2(out.find("column B") != std::string::npos, out.c_str());
    QVERIFY(!robot.firmware().homed());
    QVERIFY(!robot.firmware().motorsEnabled());
}

void TstDeltasimRobot::boardResetRestartsFirmwareAndEncoders() {
    SimulatedRobot robot;
    robot.advance(0.01);
    robot.readAll();
    std::string out;
    robot.write("M1104 CB D5 F300\n"); // a maintenance jog, allowed unhomed: moves B down
    runUntil(robot, out, "ok", 30);
    robot.advance(3.0);
    QVERIFY2(robot.hal().encoderCount(1) > 50, out.c_str());
    robot.resetBoard();
    QCOMPARE(robot.boardResets(), uint64_t(1));
    QCOMPARE(robot.hal().encoderCount(1), 0);
    robot.advance(0.01);
    const std::string banner = robot.readAll();
    QVERIFY2(banner.find("start\n") != std::string::npos, banner.c_str());
    const std::string pos = command(robot, "M114");
    QVERIFY2(pos.find("B:0") != std::string::npos, pos.c_str());
}

void TstDeltasimRobot::sameInputSameBytes() {
    auto run = []() {
        SimulatedRobot robot;
        std::string all;
        robot.write("M115\nG28\n");
        for (int k = 0; k < 3000; ++k) {
            robot.advance(0.01);
            all += robot.readAll();
        }
        all += std::to_string(robot.runnerDropMm(0)) + " " + std::to_string(robot.hal().encoderCount(2));
        return all;
    };
    const std::string a = run();
    QCOMPARE(a, run());
    QVERIFY(a.size() > 300);
}

void TstDeltasimRobot::settingsPersistInTheSettingsFile() {
    QTemporaryDir dir;
    SimConfig config;
    config.hal.settingsPath = dir.filePath("settings.bin").toStdString();
    {
        SimulatedRobot robot(config);
        robot.advance(0.01);
        const std::string banner = robot.readAll();
        QVERIFY2(banner.find("factory defaults") != std::string::npos, banner.c_str());
        command(robot, "M301 C1 P7 I8 D0.5");
        const std::string stored = command(robot, "M500");
        QVERIFY2(stored.find("Error") == std::string::npos, stored.c_str());
    }
    QVERIFY(QFileInfo(dir.filePath("settings.bin")).size() > 0);
    SimulatedRobot again(config); // a new board on the same "EEPROM"
    again.advance(0.01);
    again.readAll();
    const std::string report = command(again, "M301 C1");
    QVERIFY2(report.find("P7.0000 I8.0000 D0.5000") != std::string::npos, report.c_str());
}

void TstDeltasimRobot::watchdogArmsOnTheFirstKick() {
    delta::plant::Plant plant(delta::plant::Params::thesisPrototype());
    delta::sim::HostHal hal(plant, delta::sim::HostHalConfig{});
    hal.setTimeNs(5'000'000'000ull);
    QVERIFY(!hal.watchdogExpired(1'000'000'000ull)); // never kicked: not armed
    hal.watchdogKick();
    hal.setTimeNs(5'900'000'000ull);
    QVERIFY(!hal.watchdogExpired(1'000'000'000ull));
    hal.setTimeNs(6'000'000'001ull);
    QVERIFY(hal.watchdogExpired(1'000'000'000ull));
    // A robot whose firmware polls never trips it.
    SimulatedRobot robot;
    robot.advance(5.0);
    QCOMPARE(robot.watchdogResets(), uint64_t(0));
}

QTEST_GUILESS_MAIN(TstDeltasimRobot)
#include "tst_deltasim_robot.moc"
