// Tests of the firmware core on the simulated plant (deltasim's SimulatedRobot): homing, PID step responses, accuracy,
// alarms, e-stop.
#include <QtTest>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "core/portable/crc16.h"
#include "core/portable/delta_kinematics.h"
#include "firmware/sim/simulated_robot.h"
#include "plant_session.h"

using delta::sim::SimulatedRobot;

namespace {

// The plant session, and the counts of an M114 reply.
class Session : public delta::fw::test::PlantSession {
public:
    // Counts A, B, C from an M114 reply.
    bool counts(long c[3]) {
        const std::string r = command("M114");
        const size_t p = r.find("Count A:");
        return p != std::string::npos &&
               std::sscanf(r.c_str() + p, "Count A:%ld B:%ld C:%ld", &c[0], &c[1], &c[2]) == 3;
    }
};

bool contains(const std::string& s, const char* what) {
    return s.find(what) != std::string::npos;
}

// Thesis eq. 5.8–5.10 and 6.1: set point counts of each column for an effector position.
void thesisSetpoints(double x, double y, double z, double sp[3]) {
    delta::portable::Geometry<double> g;
    const double ax[3] = {0, 135, -130}, ay[3] = {150, -80, -86}, h[3] = {520, 520, 510};
    for (int i = 0; i < 3; ++i) {
        g.column[i].axisX = ax[i];
        g.column[i].axisY = ay[i];
        g.column[i].heightMm = h[i];
        g.column[i].linkMm = 230;
    }
    double drop[3];
    QVERIFY(delta::portable::inverse(g, x, y, z, drop));
    for (int i = 0; i < 3; ++i)
        sp[i] = drop[i] * 10000.0 / 163.0;
}

struct StepMetrics {
    double overshootPct = 0, settleMs = 0, finalError = 0, tailMaxError = 0;
    bool crcOk = false;
    size_t samples = 0;
};

// Parses a capture and computes the step metrics (settling: last time outside ±2 % of the step, at least ±2 counts).
StepMetrics captureMetrics(const std::string& reply) {
    StepMetrics m;
    std::istringstream in(reply);
    std::string line;
    struct S {
        long t, sp, pos, out;
    };
    std::vector<S> s;
    uint16_t crc = delta::portable::kCrc16Init;
    unsigned endCrc = 0;
    while (std::getline(in, line)) {
        long i, t, sp, pos, o;
        if (std::sscanf(line.c_str(), "CAP:%ld,%ld,%ld,%ld,%ld", &i, &t, &sp, &pos, &o) == 5) {
            s.push_back({t, sp, pos, o});
            crc = delta::portable::crc16Ccitt(line.data(), line.size(), crc);
        } else if (std::sscanf(line.c_str(), "CAP:END CRC%4X", &endCrc) == 1) {
            m.crcOk = endCrc == crc;
        }
    }
    m.samples = s.size();
    if (s.empty())
        return m;
    const double sp = static_cast<double>(s.back().sp), p0 = static_cast<double>(s.front().pos), step = sp - p0;
    double peak = 0;
    for (const S& x : s)
        peak = std::max(peak, (static_cast<double>(x.pos) - p0) / step);
    m.overshootPct = (peak - 1.0) * 100.0;
    const double band = std::max(2.0, 0.02 * std::fabs(step));
    for (size_t k = s.size(); k-- > 0;) {
        if (std::fabs(static_cast<double>(s[k].pos) - sp) > band) {
            m.settleMs = static_cast<double>(k + 1 < s.size() ? s[k + 1].t : s[k].t) / 1000.0;
            break;
        }
    }
    for (size_t k = s.size() * 2 / 3; k < s.size(); ++k)
        m.tailMaxError = std::max(m.tailMaxError, std::fabs(static_cast<double>(s[k].pos) - sp));
    m.finalError = sp - static_cast<double>(s.back().pos);
    return m;
}

} // namespace

class TstPlantControl : public QObject {
    Q_OBJECT
private slots:
    void homing() {
        Session s;
        QVERIFY(contains(s.out, "echo:DeltaStudio firmware"));
        QVERIFY(contains(s.command("G1 X0 Y0 Z100"), "Error:not homed: send G28"));
        QVERIFY(s.home());
        // Parked 5 mm below the switches, all released, within a few counts.
        long c[3];
        QVERIFY(s.counts(c));
        for (int i = 0; i < 3; ++i) {
            QVERIFY2(std::abs(c[i] - 307) <= 3, std::to_string(c[i]).c_str());
            QVERIFY(std::fabs(s.robot.runnerDropMm(i) - 5.0) < 0.2);
        }
        QCOMPARE(s.command("M119"), std::string("Reporting endstop status\nA: open\nB: open\nC: open\nok N0 P8 B4\n"));
    }

    void pidStepResponses() {
        Session s;
        QVERIFY(s.home());
        QVERIFY(contains(s.command("G1 X0 Y0 Z100"), "ok"));
        QVERIFY(contains(s.command("M400", 120), "ok"));
        for (int c = 0; c < 3; ++c) {
            for (int step : {300, -300}) {
                const std::string r =
                    s.command("M1101 C" + std::to_string(c) + " S" + std::to_string(step) + " T3000 R6", 60);
                QVERIFY2(contains(r, "CAP:BEGIN C"), r.substr(0, 200).c_str());
                const StepMetrics m = captureMetrics(r);
                QCOMPARE(m.samples, size_t(500));
                QVERIFY(m.crcOk);
                qInfo("column %c step %+d counts: overshoot %.1f %%, settling (2 %%) %.0f ms, steady-state error %.0f "
                      "counts",
                      'A' + c, step, m.overshootPct, m.settleMs, m.finalError);
                QVERIFY2(std::fabs(m.finalError) <= 2, "steady-state error over 2 counts");
                QVERIFY2(m.tailMaxError <= 2, "sustained oscillation in the last third of the capture");
                QVERIFY(m.overshootPct < 25);
            }
        }
    }

    void accuracyExperiment_data() {
        QTest::addColumn<QString>("setup");
        QTest::addColumn<double>("maxErrorPct");
        QTest::newRow("thesis gains, 200-count tolerance")
            << QString("M301 C0 P0.5 I0.001 D0.3 F0 V0;M301 C1 P0.5 I0.001 D0.3 F0 V0;M301 C2 P0.5 I0.001 D0.3 F0 V0;"
                       "M1106 T200 S100 E3000")
            << 10.0;
        QTest::newRow("tuned defaults") << QString("") << 0.05;
    }
    void accuracyExperiment() {
        // Thesis §7.1: home, move to (0, 0, 10 cm), read the counts; eq. 7.1 per column.
        QFETCH(QString, setup);
        QFETCH(double, maxErrorPct);
        Session s;
        for (const QString& line : setup.split(';', Qt::SkipEmptyParts))
            QVERIFY(contains(s.command(line.toStdString()), "ok"));
        QVERIFY(s.home());
        QVERIFY(contains(s.command("G1 X0 Y0 Z100"), "ok"));
        QVERIFY(contains(s.command("M400", 120), "ok"));
        long c[3];
        QVERIFY(s.counts(c));
        double sp[3];
        thesisSetpoints(0, 0, 100, sp);
        for (int i = 0; i < 3; ++i) {
            const double errorPct = (sp[i] - static_cast<double>(c[i])) / sp[i] * 100.0;
            qInfo("%s: column %c set point %.0f reached %ld error %.3f %% (thesis: A 4.25 %%, B 0.65 %%, C 4.27 %%)",
                  QTest::currentDataTag(), 'A' + i, sp[i], c[i], errorPct);
            QVERIFY(std::fabs(errorPct) <= maxErrorPct);
        }
    }

    void straightLines() {
        Session s;
        QVERIFY(s.home());
        QVERIFY(contains(s.command("G1 X-40 Y-30 Z120"), "ok"));
        QVERIFY(contains(s.command("M400", 120), "ok"));
        s.robot.write("G1 X40 Y30 Z120 F300\n");
        // The effector (truth, from the plant's forward kinematics) stays on the commanded line.
        double worst = 0;
        for (int i = 0; i < 40000; ++i) {
            s.step(0.001);
            const auto e = s.robot.effectorMm();
            // Distance from the line through (-40,-30,120) and (40,30,120).
            const double dx = e.x + 40, dy = e.y + 30, dz = e.z - 120;
            const double ux = 0.8, uy = 0.6;
            const double along = dx * ux + dy * uy;
            const double off = std::sqrt(std::max(0.0, dx * dx + dy * dy + dz * dz - along * along));
            worst = std::max(worst, off);
            if (std::fabs(e.x - 40) < 0.05 && std::fabs(e.y - 30) < 0.05)
                break;
        }
        qInfo("largest distance of the effector from the straight line: %.3f mm", worst);
        QVERIFY(worst < 0.5);
    }

    void limitSwitchAlarm() {
        Session s;
        QVERIFY(s.home());
        s.robot.faults().switchWireBroken[1] = true; // NC wire broken: reads pressed
        s.step(0.01);
        QVERIFY(contains(
            s.out, "Error:ALARM:LIMIT limit switch open (hit, or broken wire) on column B\n//action:alarm LIMIT\n"));
        QVERIFY(!s.robot.hal().motorsEnabled());
        QVERIFY(contains(s.command("G1 X0 Y0 Z100"), "Error:alarm LIMIT: send M999"));
        // The broken wire is then found by homing: the switch stays open as the runner backs off.
        QVERIFY(contains(s.command("M999"), "alarm cleared"));
        const std::string r = s.command("G28", 60);
        QVERIFY2(contains(r, "Error:ALARM:HOMING switch stays open (stuck, or broken wire) on column B"), r.c_str());
        s.robot.faults().switchWireBroken[1] = false;
        QVERIFY(contains(s.command("M999"), "ok"));
        QVERIFY(s.home());
    }

    void jogAndGeometryLimits() {
        Session s;
        QVERIFY(s.home());
        const std::string r = s.command("M1104 C0 D-20 F120", 60); // homed: refused, outside the travel
        QVERIFY2(contains(r, "Error:M1104: the jog leaves the runner's travel"), r.c_str());
        QVERIFY(contains(s.command("M665 C0 A-10"), "Error:M665"));
    }

    void followingErrorAlarm() {
        // The following-error limit E, with the stall check (which catches this first) off.
        Session s;
        QVERIFY(s.home());
        QVERIFY(contains(s.command("M1106 D0"), "ok"));
        s.robot.faults().encoderDead[2] = true;
        const std::string r = s.command("G1 X0 Y0 Z200");
        QVERIFY(contains(r, "ok"));
        s.step(20);
        QVERIFY2(
            contains(
                s.out,
                "Error:ALARM:FOLLOWING following error over the limit (stalled motor or dead encoder) on column C"),
            s.out.c_str());
        QVERIFY(!s.robot.hal().motorsEnabled());
    }

    void emergencyStopWithinOneTick() {
        Session s;
        QVERIFY(s.home());
        s.robot.write("G1 X0 Y0 Z100\n");
        s.step(1.0);
        QVERIFY(s.robot.hal().motorsEnabled());
        s.robot.write("M112\n");
        s.robot.advance(0.0011); // the bytes arrive in the next sub-step; one control tick follows
        QVERIFY(!s.robot.hal().motorsEnabled());
        for (int c = 0; c < 3; ++c)
            QCOMPARE(s.robot.hal().motorDuty(c), int16_t(0));
        s.step(0.01);
        QVERIFY(contains(s.out, "Error:ALARM:ESTOP"));
    }

    void garbageMovesNothing() {
        Session s;
        QVERIFY(s.home());
        s.step(1.0);
        double before[3];
        for (int i = 0; i < 3; ++i)
            before[i] = s.robot.runnerDropMm(i);
        for (const char* g :
             {"G1 X1e3", "N5 G1 X10*99", "G1 X10 Y10 Z-50", "\x01\x02garbage", "M1101 C9 S100 T100", "G1 X400"}) {
            const std::string r = s.command(g);
            QVERIFY2(contains(r, "Error:") && contains(r, "ok"), r.c_str());
        }
        s.step(1.0);
        for (int i = 0; i < 3; ++i)
            QVERIFY(std::fabs(s.robot.runnerDropMm(i) - before[i]) < 0.05);
    }

    void relayAutotune() {
        Session s;
        QVERIFY(s.home());
        QVERIFY(contains(s.command("G1 X0 Y0 Z100"), "ok"));
        QVERIFY(contains(s.command("M400", 120), "ok"));
        const std::string r = s.command("M303 C1 S120 H3 N4", 90);
        qInfo("%s", r.c_str());
        double ku = 0, tu = 0;
        const size_t p = r.find("Ku:");
        QVERIFY2(p != std::string::npos && std::sscanf(r.c_str() + p, "Ku:%lf Tu:%lf", &ku, &tu) == 2, r.c_str());
        QVERIFY(ku > 0 && tu > 0);
        QVERIFY(contains(r, "echo:autotune suggests M301 C1 P"));
        QVERIFY2(!contains(r, "echo:autotune sample"), "samples only when asked for with R");
    }

    void relayAutotuneSamples() {
        // M303 R<ms>: the relay's position and output every R ms while it runs, for a live plot.
        Session s;
        QVERIFY(s.home());
        QVERIFY(contains(s.command("G1 X0 Y0 Z100"), "ok"));
        QVERIFY(contains(s.command("M400", 120), "ok"));
        for (const char* bad : {"M303 C1 R2", "M303 C1 R1001", "M303 C1 R-5"}) {
            const std::string r = s.command(bad);
            QVERIFY2(
                contains(r,
                         "Error:M303: S relay duty 1..255, H hysteresis 0..1000 counts, N cycles 1..20, R sample ms"),
                r.c_str());
        }
        const std::string r = s.command("M303 C1 S120 H3 N4 R10", 90);
        double ku = 0, tu = 0, amplitude = 0;
        const size_t k = r.find("Ku:");
        QVERIFY2(k != std::string::npos &&
                     std::sscanf(r.c_str() + k, "Ku:%lf Tu:%lf amplitude:%lf", &ku, &tu, &amplitude) == 3,
                 r.c_str());
        std::istringstream lines(r);
        std::string line;
        long lastT = -1;
        int count = 0, high = 0, low = 0, flips = 0, lastO = 0;
        long minP = 1L << 30, maxP = -(1L << 30);
        while (std::getline(lines, line)) {
            long t = 0, p = 0;
            int c = -1, o = 0;
            if (line.rfind("echo:autotune sample", 0) != 0)
                continue;
            QVERIFY2(std::sscanf(line.c_str(), "echo:autotune sample C%d T%ld P%ld O%d", &c, &t, &p, &o) == 4,
                     line.c_str());
            QCOMPARE(c, 1);
            QVERIFY2(t > lastT, line.c_str());
            QVERIFY2(o == 120 || o == -120, line.c_str());
            if (lastT >= 0 && o != lastO)
                ++flips;
            (o > 0 ? high : low)++;
            lastT = t;
            lastO = o;
            minP = std::min(minP, p);
            maxP = std::max(maxP, p);
            ++count;
        }
        qInfo("%d samples over %ld ms, %d relay flips, peak-to-peak %ld counts; Ku %.4f Tu %.4f s a %.1f", count, lastT,
              flips, maxP - minP, ku, tu, amplitude);
        // One sample every 10 ms through the whole run (at least the N measured cycles and the transient).
        QVERIFY(lastT >= 1000 * 4 * tu);
        QVERIFY2(std::abs(count - (lastT / 10 + 1)) <= 2, qPrintable(QString::number(count)));
        // The relay switches twice a cycle; the samples swing about as far as the measured amplitude.
        QVERIFY(flips >= 2 * 4);
        QVERIFY(high > 0 && low > 0);
        QVERIFY2(maxP - minP >= 1.5 * amplitude, qPrintable(QString::number(maxP - minP)));
    }
};

QTEST_GUILESS_MAIN(TstPlantControl)
#include "tst_plant_control.moc"
