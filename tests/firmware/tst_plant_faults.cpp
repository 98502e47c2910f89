// The stall check on the simulated plant: dead encoder, motor off, jam, in homing and a move; normal jobs raise none.
//
// Each fault must be alarmed on its column within 100 ms of the fault and before the columns
// diverge by 2 mm; healthy work (every mode, the thesis jobs) never.
//
// The faults are the plant's (deltasim --fault KIND:COLUMN@S injects the same ones). Divergence is
// taken from the plant's TRUE runner drops: each column's deviation from its set point (the
// firmware's, in mm), as its change since the fault, and the spread of the three (largest minus
// smallest) at every millisecond from the fault until the runners have come to rest after the
// alarm (coasting included). The table in docs/deltasim.md ("Fault checks") is this test's output.
#include <QtTest>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include "firmware/core/firmware.h"
#include "firmware/sim/simulated_robot.h"
#include "plant_session.h"

using delta::sim::SimulatedRobot;

namespace {

bool contains(const std::string& s, const std::string& what) {
    return s.find(what) != std::string::npos;
}

using Session = delta::fw::test::PlantSession;

enum class Kind { DeadEncoder, MotorOff, Jam };
enum class Phase { Homing, Move };

void inject(SimulatedRobot& robot, Kind kind, int column) {
    switch (kind) {
    case Kind::DeadEncoder:
        robot.faults().encoderDead[column] = true;
        break;
    case Kind::MotorOff:
        robot.faults().motorDisconnected[column] = true;
        break;
    case Kind::Jam:
        robot.faults().runnerJammed[column] = true;
        break;
    }
}

struct Outcome {
    double alarmMs = -1;     // from the fault to the tick that raised the alarm (-1: none)
    double restMs = 0;       // from the fault to the faulty runner's rest (its last motion before the alarm)
    double divergenceMm = 0; // largest spread of the columns' deviation changes, fault to rest
    std::string alarmLine;   // the Error:ALARM line
};

// Runs from the fault on, 1 ms at a time, until 0.5 s after the alarm (or `limitS` without one).
Outcome watch(Session& s, int column, double limitS) {
    const delta::fw::Firmware& fw = s.robot.firmware();
    double k[3], base[3];
    for (int c = 0; c < 3; ++c) {
        k[c] = fw.settings().column[c].countsPerMm;
        base[c] = s.robot.runnerDropMm(c) - fw.setpoint(c) / k[c];
    }
    Outcome o;
    const size_t from = s.out.size();
    double lastDrop = s.robot.runnerDropMm(column);
    for (int ms = 1; ms <= static_cast<int>(limitS * 1000); ++ms) {
        s.step(0.001);
        double lo = 1e9, hi = -1e9;
        for (int c = 0; c < 3; ++c) {
            const double d = s.robot.runnerDropMm(c) - fw.setpoint(c) / k[c] - base[c];
            lo = std::min(lo, d);
            hi = std::max(hi, d);
        }
        o.divergenceMm = std::max(o.divergenceMm, hi - lo);
        const double drop = s.robot.runnerDropMm(column);
        if (o.alarmMs < 0 && drop != lastDrop)
            o.restMs = ms;
        lastDrop = drop;
        if (o.alarmMs < 0 && fw.alarm() != delta::portable::protocol::Alarm::None)
            o.alarmMs = ms;
        if (o.alarmMs >= 0 && ms >= o.alarmMs + 500)
            break;
    }
    const size_t a = s.out.find("Error:ALARM:", from);
    if (a != std::string::npos)
        o.alarmLine = s.out.substr(a, s.out.find('\n', a) - a);
    return o;
}

// What the stall check's falling-behind look sees in a healthy run (a replica of StallGuard's, at
// every kCheckTicks-th simulated millisecond): the largest growth of a column's error along its drive over
// the last W of a row of looks in which it never shrank by more than a count and the runner never
// went faster than at the row's first look and now is 2 counts a look slower, off the bed, the error outside T (and
// wherever it was). Its margin to StallGuard::kBehindQ4 is the margin.
struct BehindWatch {
    int ms = 0, row[3] = {0, 0, 0};
    double lastSp[3] = {0, 0, 0}, lastAlong[3] = {0, 0, 0}, rowSpeed[3] = {0, 0, 0};
    long lastPos[3] = {0, 0, 0};
    double history[3][delta::fw::StallGuard::kHistory] = {};
    double largestCounts[3] = {0, 0, 0};    // the error outside T at the end (the check's condition)
    double largestAnyCounts[3] = {0, 0, 0}; // the same wherever the error was
    void operator()(const delta::fw::Firmware& fw) {
        if (++ms % delta::fw::StallGuard::kCheckTicks != 0)
            return;
        constexpr int kLook = delta::fw::StallGuard::kCheckTicks;
        const int n = std::min<int>((fw.settings().stallMs + kLook - 1) / kLook, delta::fw::StallGuard::kHistory - 1);
        const int slot = (ms / kLook) % delta::fw::StallGuard::kHistory;
        const int then = (slot + delta::fw::StallGuard::kHistory - n) % delta::fw::StallGuard::kHistory;
        const bool onBed = fw.commanded(2) <= fw.settings().minZMm + delta::fw::StallGuard::kBedContactMm;
        for (int c = 0; c < 3; ++c) {
            const int d = fw.duty(c);
            const double sp = fw.setpoint(c);
            const long p = fw.position(c);
            const bool commanded = sp != lastSp[c];
            const double speed = d > 0 ? p - lastPos[c] : lastPos[c] - p;
            lastSp[c] = sp;
            lastPos[c] = p;
            if (!commanded || std::abs(d) < fw.settings().stallDuty) {
                row[c] = 0;
                continue;
            }
            const double along = d > 0 ? sp - p : p - sp;
            if (row[c] == 0 || along + 1 < lastAlong[c] || speed > rowSpeed[c]) {
                row[c] = 0;
                rowSpeed[c] = speed;
            }
            ++row[c];
            lastAlong[c] = along;
            history[c][slot] = along;
            if (!onBed && row[c] > n && speed + delta::fw::StallGuard::kSlowerCounts <= rowSpeed[c]) {
                largestAnyCounts[c] = std::max(largestAnyCounts[c], along - history[c][then]);
                if (along > fw.settings().toleranceCounts)
                    largestCounts[c] = std::max(largestCounts[c], along - history[c][then]);
            }
        }
    }
};

// What the stall check sees, every millisecond: the longest time (ms) each column was driven (|duty| at or above D, its
// error outside T and, with `setPointMoving`, its set point moving) without an encoder count.
struct DrivenWatch {
    bool setPointMoving;
    int streak[3] = {0, 0, 0}, longest[3] = {0, 0, 0};
    long last[3] = {0, 0, 0};
    float lastSp[3] = {0, 0, 0};
    void operator()(const delta::fw::Firmware& fw) {
        const int d0 = fw.settings().stallDuty;
        const double t = fw.settings().toleranceCounts;
        for (int c = 0; c < 3; ++c) {
            const int d = fw.duty(c);
            const long p = fw.position(c);
            const bool driven = (d >= d0 || d <= -d0) && std::fabs(fw.setpoint(c) - p) > t &&
                                (!setPointMoving || fw.setpoint(c) != lastSp[c]);
            streak[c] = p != last[c] || !driven ? 0 : streak[c] + 1;
            longest[c] = std::max(longest[c], streak[c]);
            last[c] = p;
            lastSp[c] = fw.setpoint(c);
        }
    }
};

// Feeds both watches every millisecond of `s`.
void watchEveryMs(Session& s, DrivenWatch& driven, BehindWatch& behind) {
    const delta::fw::Firmware& fw = s.robot.firmware();
    s.everyMs = [&fw, &driven, &behind] {
        driven(fw);
        behind(fw);
    };
}

void printFallBehind(const BehindWatch& behind) {
    qInfo("largest fall behind over W, the error outside T: A %.2f, B %.2f, C %.2f counts (alarm at %d); "
          "wherever the error was: A %.2f, B %.2f, C %.2f",
          behind.largestCounts[0], behind.largestCounts[1], behind.largestCounts[2],
          delta::fw::StallGuard::kBehindQ4 / 16, behind.largestAnyCounts[0], behind.largestAnyCounts[1],
          behind.largestAnyCounts[2]);
}

const char* kindName(Kind k) {
    return k == Kind::DeadEncoder ? "dead-encoder" : k == Kind::MotorOff ? "motor-off" : "jam";
}

} // namespace

class TstPlantFaults : public QObject {
    Q_OBJECT
private slots:
    void faultIsAlarmedOnItsColumnInTime_data() {
        QTest::addColumn<int>("kind");
        QTest::addColumn<int>("phase");
        QTest::addColumn<int>("column");
        for (int phase : {0, 1})
            for (int kind : {0, 1, 2})
                for (int column : {0, 1, 2}) {
                    const std::string tag = std::string(kindName(static_cast<Kind>(kind))) + ":" +
                                            static_cast<char>('A' + column) + (phase == 0 ? " homing" : " move");
                    QTest::newRow(tag.c_str()) << kind << phase << column;
                }
    }
    void faultIsAlarmedOnItsColumnInTime() {
        QFETCH(int, kind);
        QFETCH(int, phase);
        QFETCH(int, column);
        Session s;
        if (static_cast<Phase>(phase) == Phase::Homing) {
            // 1 s into G28: every runner on its way up to its switch at 6 mm/s.
            s.robot.write("G28\n");
            s.step(1.0);
            QVERIFY(s.robot.firmware().mode() == delta::fw::Firmware::Mode::Homing);
        } else {
            QVERIFY2(s.home(), s.out.c_str());
            // Down at the speed limit (6 mm/s, every runner at 6 mm/s), 1 s into the move.
            QVERIFY(contains(s.command("G1 X0 Y0 Z150 F360"), "ok"));
            s.step(1.0);
            QVERIFY(!s.robot.firmware().motionDone());
        }
        const size_t from = s.out.size();
        inject(s.robot, static_cast<Kind>(kind), column);
        const Outcome o = watch(s, column, 30.0);
        const char name = static_cast<char>('A' + column);
        qInfo("%s: alarm after %.0f ms (runner at rest after %.0f ms), largest divergence %.3f mm | %s",
              QTest::currentDataTag(), o.alarmMs, o.restMs, o.divergenceMm, o.alarmLine.c_str());
        QVERIFY2(o.alarmMs >= 0, "no alarm within 30 s");
        // Every kind from the fault, a motor off too (its runner coasts on the gearbox's inertia, its
        // encoder counting, for 55-100 ms at 6 mm/s: the falling-behind look sees it slow down under drive).
        QVERIFY2(o.alarmMs <= 100, qPrintable(QString("alarm after %1 ms").arg(o.alarmMs)));
        QVERIFY2(o.divergenceMm < 2.0, qPrintable(QString("columns diverged by %1 mm").arg(o.divergenceMm)));
        QVERIFY2(o.alarmLine == std::string("Error:ALARM:STALL no encoder motion under drive on column ") + name,
                 o.alarmLine.c_str());
        QVERIFY(!s.robot.hal().motorsEnabled());
        if (static_cast<Phase>(phase) == Phase::Homing) {
            s.step(0.1);
            QVERIFY2(contains(s.out.substr(from), "Error:G28 failed: alarm\nok"), s.out.substr(from).c_str());
            QVERIFY(!s.robot.firmware().homed());
        }
    }

    // With the stall check off (M1106 D0), a homing whose encoder saw no motion still fails, on its column.
    void homingWithoutEncoderMotionFails() {
        Session s;
        QVERIFY(contains(s.command("M1106 D0"), "ok"));
        s.robot.faults().encoderDead[1] = true;
        const std::string r = s.command("G28", 180);
        QVERIFY2(contains(r, "Error:ALARM:HOMING homing saw no encoder motion on column B\n"), r.c_str());
        QVERIFY2(contains(r, "Error:G28 failed: alarm\nok"), r.c_str());
        QVERIFY(!s.robot.firmware().homed());
    }

    // A stall in homing with the stall check off (M1106 D0): the homing time-out names the column,
    // and comes when the paths at the homing speeds are over, not at a fixed 120 s. The bound
    // (settings.h, homingBoundMs) for a travel t, back-off B 5 mm, speeds H and L 2 mm/s, S 100 ms:
    // 1.25 · ((t + 4 B)/H + 3 B/L) + 2 · (S + 1 s).
    void homingTimeoutFollowsTheTravel_data() {
        QTest::addColumn<QString>("setup");
        QTest::addColumn<double>("boundS");
        QTest::newRow("defaults: travel 420 mm, H 6 mm/s") << QString() << 1.25 * (440.0 / 6 + 7.5) + 2.2;
        QTest::newRow("M1105 H12") << QString("M1105 H12") << 1.25 * (440.0 / 12 + 7.5) + 2.2;
        QTest::newRow("M665 travel 300 mm")
            << QString("M665 C0 B300;M665 C1 B300;M665 C2 B300") << 1.25 * (320.0 / 6 + 7.5) + 2.2;
    }
    void homingTimeoutFollowsTheTravel() {
        QFETCH(QString, setup);
        QFETCH(double, boundS);
        Session s;
        QVERIFY(contains(s.command("M1106 D0"), "ok"));
        for (const QString& line : setup.split(';', Qt::SkipEmptyParts)) {
            const std::string r = s.command(line.toStdString());
            QVERIFY2(contains(r, "ok") && !contains(r, "Error"), r.c_str());
        }
        s.robot.faults().runnerJammed[2] = true;
        const size_t from = s.out.size();
        const double start = s.robot.timeS();
        double alarmS = -1;
        s.everyMs = [&] {
            if (alarmS < 0 && s.out.find("Error:ALARM:", from) != std::string::npos)
                alarmS = s.robot.timeS() - start;
        };
        const std::string r = s.command("G28", 180);
        s.everyMs = nullptr;
        QVERIFY2(contains(r, "Error:ALARM:HOMING homing timed out on column C\n"), r.c_str());
        qInfo("alarm %.2f s after G28, bound %.2f s", alarmS, boundS);
        QVERIFY2(std::abs(alarmS - boundS) < 0.1, qPrintable(QString("alarm after %1 s").arg(alarmS)));
        QVERIFY(!s.robot.firmware().homed());
    }

    // Normal work never trips the checks: slow moves with the sticky runners, reversals, large steps,
    // the relay autotune at a strong relay, single-runner jogs (thesis friction: A and C rougher than B).
    void normalJobsRaiseNoAlarm() {
        Session s;
        // The longest time a column was driven without a count: its margin to W is the check's margin.
        const delta::fw::Firmware& fw = s.robot.firmware();
        DrivenWatch driven{false};
        BehindWatch behind;
        watchEveryMs(s, driven, behind);
        QVERIFY2(s.home(), s.out.c_str());
        const char* job[] = {"G1 X0 Y0 Z200 F360",   "G1 X0 Y0 Z199.9 F6",    "G1 X0 Y0 Z200 F6",
                             "G1 X30 Y-20 Z180 F30", "G1 X-30 Y20 Z180 F360", "G1 X-30 Y20 Z181 F60",
                             "G1 X-30 Y20 Z180 F60", "G1 X0 Y0 Z150",         "G1 X10 Y0 Z150 F30",
                             "G1 X-10 Y0 Z150 F360", "G1 X0 Y0 Z100"};
        for (const char* line : job)
            QVERIFY2(contains(s.command(line, 120), "ok"), line);
        QVERIFY(contains(s.command("M400", 200), "ok"));
        for (int c = 0; c < 3; ++c) {
            for (int step : {800, -800, 20, -20, 3}) {
                const std::string r =
                    s.command("M1101 C" + std::to_string(c) + " S" + std::to_string(step) + " T1500 R3", 60);
                QVERIFY2(contains(r, "CAP:END"), r.substr(0, 300).c_str());
            }
            for (const char* relay : {" S255 H3 N3", " S170 H10 N3"}) {
                const std::string tune = s.command("M303 C" + std::to_string(c) + relay, 90);
                QVERIFY2(contains(tune, "echo:autotune suggests"), tune.c_str());
            }
            for (const char* jog : {" D-3 F240", " D3 F240", " D0.05 F6", " D-0.05 F6"}) {
                const std::string r = s.command("M1104 C" + std::to_string(c) + jog, 60);
                QVERIFY2(!contains(r, "Error") && contains(r, "ok"), r.c_str());
            }
        }
        QVERIFY(contains(s.command("G28", 180), "ok"));
        qInfo("longest driven without a count: A %d ms, B %d ms, C %d ms (W %d ms)", driven.longest[0],
              driven.longest[1], driven.longest[2], fw.settings().stallMs);
        printFallBehind(behind);
        QVERIFY(*std::max_element(behind.largestCounts, behind.largestCounts + 3) <
                delta::fw::StallGuard::kBehindQ4 / 16.0);
        QVERIFY2(!contains(s.out, "Error:"), s.out.c_str());
        QVERIFY(s.robot.firmware().alarm() == delta::portable::protocol::Alarm::None);
    }

    // The thesis drawing job puts the pen on the bed (Z 0): the bed holds the effector while a
    // column's PID pushes on at a set point that does not move. Pressing is not a stall: nothing
    // is expected to move there. (It raised STALL on column B at stroke 1 when the check ignored
    // whether the set point moved.) The pick-and-place job: fast moves, the gripper, dwells.
    void thesisJobsRaiseNoAlarm_data() {
        QTest::addColumn<QString>("file");
        QTest::newRow("drawing") << QStringLiteral("thesis-drawing.gcode");
        QTest::newRow("pick-place") << QStringLiteral("thesis-pick-place.gcode");
    }
    void thesisJobsRaiseNoAlarm() {
        QFETCH(QString, file);
        Session s;
        const delta::fw::Firmware& fw = s.robot.firmware();
        DrivenWatch driven{true};
        BehindWatch behind;
        watchEveryMs(s, driven, behind);
        QFile job(QStringLiteral(DELTA_SOURCE_DIR "/resources/jobs/") + file);
        QVERIFY(job.open(QIODevice::ReadOnly | QIODevice::Text));
        int lines = 0;
        while (!job.atEnd()) {
            const std::string line = job.readLine().trimmed().toStdString();
            if (line.empty() || line[0] == ';')
                continue;
            const std::string r = s.command(line, 240);
            QVERIFY2(contains(r, "ok") && !contains(r, "Error"), (line + ": " + r).c_str());
            ++lines;
        }
        QVERIFY(contains(s.command("M400", 240), "ok"));
        QVERIFY(lines > 10);
        // What the checks saw, with their margins: the longest a column was driven, its set point
        // moving, without a count (71 ms on B in the drawing, pressing on the bed, when this was
        // written), against W (x kBedContactFactor on the bed); the largest fall behind.
        qInfo("longest driven without a count: A %d ms, B %d ms, C %d ms (W %d ms, x %d on the bed)", driven.longest[0],
              driven.longest[1], driven.longest[2], fw.settings().stallMs, delta::fw::StallGuard::kBedContactFactor);
        printFallBehind(behind);
        QVERIFY(*std::max_element(behind.largestCounts, behind.largestCounts + 3) <
                delta::fw::StallGuard::kBehindQ4 / 16.0);
        if (file == QLatin1String("thesis-drawing.gcode"))
            QVERIFY(*std::max_element(driven.longest, driven.longest + 3) >
                    fw.settings().stallMs); // the case the bed window guards
        QVERIFY2(!contains(s.out, "ALARM"), s.out.c_str());
        QVERIFY(s.robot.firmware().alarm() == delta::portable::protocol::Alarm::None);
    }

    // M1106 reports and sets the stall words; bad values are refused and change nothing.
    void stallSettings() {
        Session s;
        QVERIFY(contains(s.command("M1106"), "echo:M1106 T3 S100 E1500 D160 W50\n"));
        QVERIFY(contains(s.command("M1106 D200 W80"), "ok"));
        QVERIFY(contains(s.command("M1106"), "echo:M1106 T3 S100 E1500 D200 W80\n"));
        for (const char* bad : {"M1106 D256", "M1106 D-1", "M1106 W5", "M1106 W2001"}) {
            const std::string r = s.command(bad);
            QVERIFY2(contains(r, "Error:M1106: need T 0..100000 counts, S 0..60000 ms, E > T, D 0..255 duty (0: off), "
                                 "W 10..2000 ms\n"),
                     r.c_str());
        }
        QVERIFY(contains(s.command("M1106"), "echo:M1106 T3 S100 E1500 D200 W80\n"));
    }
};

QTEST_GUILESS_MAIN(TstPlantFaults)
#include "tst_plant_faults.moc"
