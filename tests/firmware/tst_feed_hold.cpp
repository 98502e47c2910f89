// Tests of the firmware's feed hold (bytes 0x81 hold, 0x82 resume) on the small test board: along the path, across move
// boundaries, in a dwell, a jog, homing and at rest.
#include <QtTest>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "core/portable/protocol.h"
#include "test_hal.h"

using delta::fw::test::Rig;
namespace protocol = delta::portable::protocol;

namespace {

bool contains(const std::string& s, const char* what) {
    return s.find(what) != std::string::npos;
}

using P3 = std::array<double, 3>;

double dist(const P3& a, const P3& b) {
    return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

// Distance of p from the polyline through `corners`, and the arc length to its nearest point.
double offPath(const P3& p, const std::vector<P3>& corners, double* along = nullptr) {
    double best = 1e9, before = 0;
    for (size_t i = 0; i + 1 < corners.size(); ++i) {
        const P3& a = corners[i];
        const P3& b = corners[i + 1];
        double ab2 = 0, t = 0;
        for (int k = 0; k < 3; ++k) {
            ab2 += (b[k] - a[k]) * (b[k] - a[k]);
            t += (p[k] - a[k]) * (b[k] - a[k]);
        }
        t = ab2 > 0 ? std::clamp(t / ab2, 0.0, 1.0) : 0.0;
        P3 q;
        for (int k = 0; k < 3; ++k)
            q[k] = a[k] + t * (b[k] - a[k]);
        const double d = dist(p, q);
        if (d < best) {
            best = d;
            if (along)
                *along = before + t * std::sqrt(ab2);
        }
        before += std::sqrt(ab2);
    }
    return best;
}

P3 commanded(const Rig& rig) {
    return {rig.fw.commanded(0), rig.fw.commanded(1), rig.fw.commanded(2)};
}
P3 setpoints(const Rig& rig) {
    return {rig.fw.setpoint(0), rig.fw.setpoint(1), rig.fw.setpoint(2)};
}

// The line after the line `line` in `text` (empty: none).
std::string lineAfter(const std::string& text, const std::string& line) {
    const size_t at = text.find(line + "\n");
    if (at == std::string::npos)
        return {};
    const size_t start = at + line.size() + 1;
    const size_t end = text.find('\n', start);
    return end == std::string::npos ? std::string() : text.substr(start, end - start);
}

void sendByte(Rig& rig, uint8_t b) {
    rig.fw.onRxByte(b);
}

} // namespace

class TstFeedHold : public QObject {
    Q_OBJECT
private slots:
    void capabilityIsAdvertised() {
        Rig rig;
        QVERIFY(contains(rig.command("M115"), "Cap:FEED_HOLD:1\n"));
    }

    // A hold in the first of three moves, stopping beyond its corner: the commanded point stays on
    // the path, stops within u0²/2a, stands still while held, and resume runs the rest of the
    // same path to its end. For the IK every tick and every 8 ticks (the Mega's).
    void holdAcrossAMoveBoundaryAndResume_data() {
        QTest::addColumn<int>("divider");
        QTest::newRow("IK every tick") << 1;
        QTest::newRow("IK every 8 ticks") << 8;
    }
    void holdAcrossAMoveBoundaryAndResume() {
        QFETCH(int, divider);
        Rig rig;
        QVERIFY(rig.home());
        QVERIFY(contains(rig.command("M1105 I" + std::to_string(divider) + " A10"), "ok"));
        rig.command("G1 X-20 Y0 Z250 F360");
        rig.command("M400", 60000);
        const std::vector<P3> corners = {{-20, 0, 250}, {-10, 0, 250}, {-5, 3, 250}, {10, 3, 245}};
        rig.send("G1 X-10 Y0 Z250\nG1 X-5 Y3 Z250\nG1 X10 Y3 Z245\n");
        const double a = 10;
        // The commanded point (the planner's) changes every `divider` ticks: speeds over that window.
        std::vector<P3> trace{commanded(rig)};
        const auto speed = [&](int window) { // along the path
            const size_t n = trace.size();
            const size_t w = std::min<size_t>(static_cast<size_t>(window), n - 1);
            double s1 = 0, s0 = 0;
            offPath(trace[n - 1], corners, &s1);
            offPath(trace[n - 1 - w], corners, &s0);
            return w == 0 ? 0.0 : (s1 - s0) * 1000.0 / double(w);
        };
        // Run until the commanded point is 1 mm before the first corner.
        for (int i = 0; i < 60000 && trace.back()[0] < -11.0; ++i) {
            rig.tickOnce();
            trace.push_back(commanded(rig));
        }
        P3 last = trace.back();
        QVERIFY2(last[0] >= -11.0 && last[0] < -10.5, rig.hal.tx.c_str());
        // The planned speed here (a whole window after the last sample, for the divider).
        while (divider > 1 && rig.fw.ticks() % static_cast<uint32_t>(divider) != 1) {
            rig.tickOnce();
            trace.push_back(commanded(rig));
        }
        last = trace.back();
        const double v0 = speed(divider);
        QVERIFY2(v0 > 4.0, std::to_string(v0).c_str());
        const size_t from = rig.hal.tx.size();
        sendByte(rig, protocol::kFeedHoldByte);
        // Decelerating: the path length run, how far the speed ever exceeded the hold's ramp
        // v0 - a·t, the distance from the path and the set-point steps per tick.
        double run = 0, overRamp = 0, worstOff = 0;
        P3 sp = setpoints(rig);
        double worstSpStep = 0;
        bool heldSeen = false;
        int ticks = 0;
        for (; ticks < 5000 && !heldSeen; ++ticks) {
            rig.tickOnce();
            const P3 p = commanded(rig);
            trace.push_back(p);
            run += dist(p, last);
            last = p;
            const double ramp = std::max(0.0, v0 - a * (ticks + 1 - divider) * 0.001);
            overRamp = std::max(overRamp, speed(divider) - ramp);
            worstOff = std::max(worstOff, offPath(p, corners));
            const P3 s = setpoints(rig);
            worstSpStep = std::max(worstSpStep, dist(s, sp));
            sp = s;
            heldSeen = contains(rig.hal.tx.substr(from), "echo:hold\n");
        }
        QVERIFY2(heldSeen, rig.hal.tx.substr(from).c_str());
        // A position report follows echo:hold: where it stopped (the counts of the held runners).
        const std::string heldReport = lineAfter(rig.hal.tx.substr(from), "echo:hold");
        QVERIFY2(heldReport.rfind("X:", 0) == 0, heldReport.c_str());
        const std::string counts = " Count A:" + std::to_string(rig.fw.position(0)) +
                                   " B:" + std::to_string(rig.fw.position(1)) +
                                   " C:" + std::to_string(rig.fw.position(2));
        QVERIFY2(contains(heldReport, counts.c_str()), heldReport.c_str());
        const double bound = v0 * v0 / (2 * a);
        qInfo(
            "divider %d: v0 %.3f mm/s, stopped after %.4f mm (u0^2/2a %.4f mm), echo:hold after %d ticks, off the path "
            "%.2e mm, speed above the ramp v0 - a t at most %.4f mm/s, largest set-point step %.3f counts",
            divider, v0, run, bound, ticks, worstOff, overRamp, worstSpStep);
        // Along the path: beyond the corner at X -10 (it stopped in the second move).
        QVERIFY(commanded(rig)[0] > -10.0);
        QVERIFY(run <= bound * 1.01 + v0 * 0.001);
        QVERIFY(run >= bound * 0.95);
        QVERIFY(worstOff < 1e-3);
        QVERIFY2(overRamp < 0.05, std::to_string(overRamp).c_str());
        // No jump: a set-point step never exceeds what the speed before the hold gave per tick.
        const double countsPerMm = rig.fw.settings().column[0].countsPerMm;
        QVERIFY(worstSpStep <= v0 * 0.001 * countsPerMm * 1.6 + 0.01);
        // Held: nothing moves for 2 s, nothing more is executed.
        const P3 heldAt = commanded(rig);
        const P3 heldSp = setpoints(rig);
        const size_t executed = rig.hal.executed.size();
        rig.run(2000);
        QCOMPARE(dist(commanded(rig), heldAt), 0.0);
        QCOMPARE(dist(setpoints(rig), heldSp), 0.0);
        QCOMPARE(rig.hal.executed.size(), executed);
        QVERIFY(!rig.fw.motionDone());
        // Resume: the same path from there, speeding up at a at most, to the last corner.
        const size_t resumedFrom = rig.hal.tx.size();
        sendByte(rig, protocol::kResumeByte);
        double worstAccel = 0, prevV = 0, worstSpStepResume = 0;
        worstOff = 0;
        for (int i = 0; i < 60000 && !rig.fw.motionDone(); ++i) {
            rig.tickOnce();
            trace.push_back(commanded(rig));
            worstOff = std::max(worstOff, offPath(trace.back(), corners));
            if (i % 8 == 7) { // over 8 ticks (the divider's window, and above the floats' noise)
                const double v = speed(8);
                worstAccel = std::max(worstAccel, (v - prevV) * 1000.0 / 8);
                prevV = v;
            }
            const P3 s = setpoints(rig);
            worstSpStepResume = std::max(worstSpStepResume, dist(s, sp));
            sp = s;
        }
        QVERIFY(contains(rig.hal.tx.substr(resumedFrom), "echo:resumed\n"));
        const std::string resumedReport = lineAfter(rig.hal.tx.substr(resumedFrom), "echo:resumed");
        QVERIFY2(resumedReport.rfind("X:", 0) == 0 && contains(resumedReport, " Count A:"), resumedReport.c_str());
        QVERIFY(rig.fw.motionDone());
        QVERIFY(dist(commanded(rig), corners.back()) < 1e-3);
        QVERIFY(worstOff < 1e-3);
        qInfo("resume: largest acceleration %.2f mm/s² (a = %.0f), largest set-point step %.3f counts", worstAccel, a,
              worstSpStepResume);
        QVERIFY(worstAccel <= a * 1.05);
        QVERIFY(worstSpStepResume <= v0 * 0.001 * countsPerMm * 1.6 + 0.01);
    }

    // A hold while idle holds at once; a move sent meanwhile waits for the resume.
    void holdAtRestHoldsTheQueue() {
        Rig rig;
        QVERIFY(rig.home());
        rig.command("G1 X0 Y0 Z250");
        rig.command("M400", 60000);
        size_t from = rig.hal.tx.size();
        sendByte(rig, protocol::kFeedHoldByte);
        QVERIFY(rig.runUntil("echo:hold\n", 20, from));
        const P3 at = commanded(rig);
        const size_t executed = rig.hal.executed.size();
        rig.send("G1 X5 Y0 Z250\nM280 P0 S90\n");
        rig.run(1500);
        QCOMPARE(dist(commanded(rig), at), 0.0);
        QCOMPARE(rig.hal.executed.size(), executed); // neither the move nor the gripper ran
        QCOMPARE(rig.hal.servoUs, uint16_t(0));
        from = rig.hal.tx.size();
        sendByte(rig, protocol::kResumeByte);
        QVERIFY(rig.runUntil("echo:resumed\n", 20, from));
        rig.run(50);
        for (int i = 0; i < 60000 && !rig.fw.motionDone(); ++i)
            rig.tickOnce();
        QVERIFY(std::fabs(rig.fw.commanded(0) - 5.0f) < 1e-3f);
        QCOMPARE(rig.hal.executed.size(), executed + 2);
        QVERIFY(rig.hal.servoUs != 0);
    }

    // A dwell's timer stands still while held.
    void holdPausesADwell() {
        Rig rig;
        size_t from = rig.hal.tx.size();
        rig.send("G4 P1000\n");
        rig.run(300);
        sendByte(rig, protocol::kFeedHoldByte);
        QVERIFY(rig.runUntil("echo:hold\n", 20, from));
        rig.run(2000);
        QVERIFY(!rig.hasOk(from)); // 2.3 s after a 1 s dwell: still waiting
        sendByte(rig, protocol::kResumeByte);
        int waited = 0;
        while (!rig.hasOk(from) && waited < 3000) {
            rig.tickOnce();
            ++waited;
        }
        QVERIFY(rig.hasOk(from));
        qInfo("dwell ended %d ms after the resume (700 left)", waited);
        QVERIFY(waited >= 680 && waited <= 720);
    }

    // A single-runner jog decelerates at M1105 A, holds, and goes on to its target on resume.
    void holdDuringARunnerJog() {
        Rig rig;
        QVERIFY(contains(rig.command("M1105 A20"), "ok"));
        const float start = static_cast<float>(rig.fw.position(0));
        const size_t from = rig.hal.tx.size();
        rig.send("M1104 C0 D-5 F240\n"); // 4 mm/s up
        rig.run(500);
        sendByte(rig, protocol::kFeedHoldByte);
        float last = rig.fw.setpoint(0);
        const float countsPerMm = rig.fw.settings().column[0].countsPerMm;
        const float vStep = 4.0f * countsPerMm / 1000.0f; // counts a tick at the jog's speed
        float travelled = 0;
        bool held = false;
        for (int i = 0; i < 3000 && !held; ++i) {
            rig.tickOnce();
            const float s = rig.fw.setpoint(0);
            QVERIFY(std::fabs(s - last) <= vStep + 0.01f);
            travelled += std::fabs(s - last);
            last = s;
            held = contains(rig.hal.tx.substr(from), "echo:hold\n");
        }
        QVERIFY(held);
        const float bound = 16.0f / (2 * 20.0f) * countsPerMm; // v²/2a in counts
        qInfo("jog: stopped %.1f counts after the hold (v²/2a %.1f counts)", travelled, bound);
        QVERIFY(travelled <= bound * 1.02f + vStep && travelled >= bound * 0.9f);
        const float heldAt = rig.fw.setpoint(0);
        rig.run(1000);
        QCOMPARE(rig.fw.setpoint(0), heldAt);
        QVERIFY(!rig.hasOk(from));
        sendByte(rig, protocol::kResumeByte);
        for (int i = 0; i < 20000 && !rig.hasOk(from); ++i)
            rig.tickOnce();
        QVERIFY(rig.hasOk(from));
        QVERIFY2(std::fabs(rig.fw.setpoint(0) - (start - 5.0f * countsPerMm)) < 1.0f, rig.hal.tx.substr(from).c_str());
    }

    // Homing is not held: it finishes, then the hold holds what comes after it.
    void homingFinishesThenHolds() {
        Rig rig;
        const size_t from = rig.hal.tx.size();
        rig.send("G28\nG1 X0 Y0 Z250\n");
        rig.run(200);
        sendByte(rig, protocol::kFeedHoldByte);
        QVERIFY(rig.runUntil("echo:hold\n", 120000, from));
        QVERIFY(rig.fw.homed());
        const std::string out = rig.hal.tx.substr(from);
        QVERIFY2(out.find("ok") < out.find("echo:hold"), out.c_str()); // G28's ok came first
        const P3 at = commanded(rig);
        rig.run(1000);
        QCOMPARE(dist(commanded(rig), at), 0.0); // the move after it waits
        sendByte(rig, protocol::kResumeByte);
        rig.run(50);
        for (int i = 0; i < 60000 && !rig.fw.motionDone(); ++i)
            rig.tickOnce();
        QVERIFY2(std::fabs(rig.fw.commanded(2) - 250.0f) < 1e-3f,
                 (std::to_string(rig.fw.commanded(2)) + rig.hal.tx.substr(from)).c_str());
    }

    // A quick stop (the abort) ends a hold: the queue is flushed, nothing resumes.
    void quickStopEndsAHold() {
        Rig rig;
        QVERIFY(rig.home());
        rig.command("G1 X0 Y0 Z250");
        rig.command("M400", 60000);
        rig.send("G1 X10 Y0 Z250\n");
        rig.run(300);
        size_t from = rig.hal.tx.size();
        sendByte(rig, protocol::kFeedHoldByte);
        QVERIFY(rig.runUntil("echo:hold\n", 2000, from));
        sendByte(rig, protocol::kJogCancelByte);
        QVERIFY(rig.runUntil("//action:cancel", 50, from));
        QVERIFY(rig.fw.motionDone() || (rig.run(500), rig.fw.motionDone()));
        const P3 at = commanded(rig);
        QVERIFY(at[0] < 10.0);
        // Not held any more: the next move runs at once.
        rig.command("G1 X0 Y0 Z245");
        rig.command("M400", 60000);
        QVERIFY(std::fabs(rig.fw.commanded(2) - 245.0f) < 1e-3f);
    }

    // The bytes are not part of a line: one in the middle of a line leaves the line intact.
    void bytesInsideALineAreOutOfBand() {
        Rig rig;
        const size_t from = rig.hal.tx.size();
        rig.send("M1");
        sendByte(rig, protocol::kFeedHoldByte);
        rig.send("14\n");
        rig.run(20);
        QVERIFY(contains(rig.hal.tx.substr(from), "echo:hold\n"));
        sendByte(rig, protocol::kResumeByte);
        QVERIFY(rig.runUntil("X:", 50, from));
        QVERIFY(!contains(rig.hal.tx.substr(from), "Error"));
    }
};

QTEST_GUILESS_MAIN(TstFeedHold)
#include "tst_feed_hold.moc"
