// Tests of the firmware's executing-line report ("echo:exec T<tag> J<line> P<per mille>", Cap:EXEC_REPORT) on the
// small test board: the line and the part of it done against the planner's commanded point at the report's tick,
// the rate limit, silence at rest, and the reports at a feed hold, a resume, a quick stop and an emergency stop.
#include <QtTest>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "core/portable/protocol.h"
#include "test_hal.h"

using delta::fw::test::Rig;
namespace protocol = delta::portable::protocol;

namespace {

using P3 = std::array<double, 3>;

struct Report {
    int tag = -1;
    long line = -1;
    int perMille = -1;
    std::string event;
    uint32_t tick = 0;
    P3 commanded{};
};

// "echo:exec T7 J3 P250[ held]" into r; false for any other line.
bool parseReport(const std::string& l, Report& r) {
    const std::string prefix = protocol::kExecReport;
    if (l.rfind(prefix, 0) != 0)
        return false;
    char event[32] = {0};
    const int n = std::sscanf(l.c_str() + prefix.size(), "%d J%ld P%d %31s", &r.tag, &r.line, &r.perMille, event);
    if (n < 3)
        return false;
    r.event = n == 4 ? event : "";
    return true;
}

// One planned move of a job: the job line (M1108's count) and its segment.
struct Move {
    long line;
    P3 from, to;
};

double length(const Move& m) {
    double s = 0;
    for (int k = 0; k < 3; ++k)
        s += (m.to[k] - m.from[k]) * (m.to[k] - m.from[k]);
    return std::sqrt(s);
}

// Distance of p from the move's segment, and the distance along it of p's nearest point.
double offSegment(const P3& p, const Move& m, double* along) {
    const double len = length(m);
    double t = 0;
    for (int k = 0; k < 3; ++k)
        t += (p[k] - m.from[k]) * (m.to[k] - m.from[k]);
    t = len > 0 ? std::clamp(t / (len * len), 0.0, 1.0) : 0.0;
    double d = 0;
    for (int k = 0; k < 3; ++k) {
        const double q = m.from[k] + t * (m.to[k] - m.from[k]);
        d += (p[k] - q) * (p[k] - q);
    }
    *along = t * len;
    return std::sqrt(d);
}

// Runs the rig, collecting every exec report with the tick it appeared at and the commanded point then.
class Collector {
public:
    explicit Collector(Rig& rig) : rig_(rig), scanned_(rig.hal.tx.size()) {}
    void tick() {
        rig_.tickOnce();
        scan();
    }
    void run(int ms) {
        for (int i = 0; i < ms; ++i)
            tick();
    }
    // Runs until a report satisfies `until` (or timeout); true when one did.
    template <typename F> bool runUntil(F until, int timeoutMs) {
        for (int i = 0; i < timeoutMs; ++i) {
            const size_t before = reports.size();
            tick();
            for (size_t k = before; k < reports.size(); ++k)
                if (until(reports[k]))
                    return true;
        }
        return false;
    }
    std::vector<Report> reports;

private:
    void scan() {
        size_t e;
        while ((e = rig_.hal.tx.find('\n', scanned_)) != std::string::npos) {
            const std::string line = rig_.hal.tx.substr(scanned_, e - scanned_);
            scanned_ = e + 1;
            Report r;
            if (parseReport(line, r)) {
                r.tick = rig_.fw.ticks();
                r.commanded = {rig_.fw.commanded(0), rig_.fw.commanded(1), rig_.fw.commanded(2)};
                reports.push_back(r);
            }
        }
    }
    Rig& rig_;
    size_t scanned_;
};

// The job of most tests: from (-20, 0, 250), four moves with a gripper command and a dwell between.
// Job lines (M1108's count): 1, 2 moves; 3 M280; 4 G4; 5, 6 moves.
const std::vector<Move> kMoves = {
    {1, {-20, 0, 250}, {-10, 0, 250}},
    {2, {-10, 0, 250}, {-10, 10, 250}},
    {5, {-10, 10, 250}, {0, 10, 245}},
    {6, {0, 10, 245}, {5, 0, 250}},
};
const char* const kJob =
    "G1 X-10 Y0 Z250 F600\nG1 X-10 Y10 Z250\nM280 P0 S90\nG4 P300\nG1 X0 Y10 Z245\nG1 X5 Y0 Z250\n";

void startJob(Rig& rig, int divider = 1) {
    QVERIFY(rig.home());
    QVERIFY(rig.command("M1105 I" + std::to_string(divider)).find("ok") != std::string::npos);
    rig.command("G1 X-20 Y0 Z250 F600");
    rig.command("M400", 60000);
    QVERIFY(rig.command("M1108 S1 T7").find("ok") != std::string::npos);
}

const Move* moveOf(long line) {
    for (const Move& m : kMoves)
        if (m.line == line)
            return &m;
    return nullptr;
}

} // namespace

class TstExecReport : public QObject {
    Q_OBJECT
private slots:
    void capabilityIsAdvertised() {
        Rig rig;
        QVERIFY(rig.command("M115").find(std::string("Cap:EXEC_REPORT:1\n")) != std::string::npos);
    }

    // Without a job line count (M1108 S1) nothing is reported, moving or not.
    void silentWithoutAJobCount() {
        Rig rig;
        QVERIFY(rig.home());
        Collector c(rig);
        rig.send("G1 X-10 Y0 Z250 F600\nG1 X-10 Y10 Z250\n");
        c.run(4000);
        QVERIFY(c.reports.empty());
    }

    // Every report names the move the commanded point is on (exactly, with the IK every tick; at
    // most one move off, with it every 8 ticks as on the Mega), and P/1000 of the move's length is
    // where the point is along it; the lines never go back; periodic reports are at least
    // kExecReportMs apart; a wait (M280 then G4) is reported as the command that waits; at the
    // end J6 P1000, then silence.
    void reportFollowsTheExecutingMove_data() {
        QTest::addColumn<int>("divider");
        QTest::newRow("IK every tick") << 1;
        QTest::newRow("IK every 8 ticks") << 8;
    }
    void reportFollowsTheExecutingMove() {
        QFETCH(int, divider);
        Rig rig;
        startJob(rig, divider);
        Collector c(rig);
        rig.send(kJob);
        QVERIFY2(c.runUntil([](const Report& r) { return r.line == 6 && r.perMille == protocol::kExecDone; }, 60000),
                 rig.hal.tx.c_str());
        const size_t endReports = c.reports.size();
        c.run(3000);
        QCOMPARE(c.reports.size(), endReports); // at rest: nothing changes, nothing is sent

        long lastLine = 0;
        int lastPerMille = -1;
        uint32_t lastTick = 0;
        bool sawDwell = false;
        int movesSeen = 0;
        for (size_t i = 0; i < c.reports.size(); ++i) {
            const Report& r = c.reports[i];
            const std::string at =
                "report " + std::to_string(i) + " J" + std::to_string(r.line) + " P" + std::to_string(r.perMille);
            QCOMPARE(r.tag, 7);
            QVERIFY2(r.event.empty(), at.c_str());
            QVERIFY2(r.line > lastLine || (r.line == lastLine && r.perMille >= lastPerMille), at.c_str());
            if (i > 0)
                QVERIFY2(r.tick - lastTick >= protocol::kExecReportMs, at.c_str());
            lastLine = r.line;
            lastPerMille = r.perMille;
            lastTick = r.tick;
            if (r.line == 0)
                continue;
            if (const Move* m = moveOf(r.line); m && r.perMille < protocol::kExecDone) {
                ++movesSeen;
                double along = 0;
                const double off = offSegment(r.commanded, *m, &along);
                if (divider == 1) {
                    QVERIFY2(off < 1e-3, at.c_str());
                    QVERIFY2(std::fabs(along - r.perMille / 1000.0 * length(*m)) < 0.02, at.c_str());
                } else {
                    // The commanded point (the IK sample's) may be on the move before or after.
                    bool near = off < 1e-3;
                    for (const Move& o : kMoves)
                        if (std::abs(int(&o - &kMoves[0]) - int(m - &kMoves[0])) == 1)
                            near = near || offSegment(r.commanded, o, &along) < 1e-3;
                    QVERIFY2(near, at.c_str());
                }
                continue;
            }
            // Not a move running: the planner is empty, the point rests at the end of move 2 (lines 3, 4) or 6.
            const P3 end = r.line <= 4 ? kMoves[1].to : kMoves[3].to;
            double d = 0;
            for (int k = 0; k < 3; ++k)
                d += (r.commanded[k] - end[k]) * (r.commanded[k] - end[k]);
            QVERIFY2(std::sqrt(d) < 1e-3, at.c_str());
            if (r.line == 4 && r.perMille == 0)
                sawDwell = true;
            QVERIFY2(r.line != 4 || r.perMille == 0 || r.perMille == protocol::kExecDone, at.c_str());
        }
        QVERIFY(sawDwell);
        QVERIFY2(movesSeen >= 10, std::to_string(movesSeen).c_str()); // the moves take ~5 s: ~10 reports a second
        // The rate: ~10 a second at most, a few tens of bytes each.
        const double seconds = (c.reports.back().tick - c.reports.front().tick) / 1000.0;
        QVERIFY2(c.reports.size() <= seconds * 10 + 2, std::to_string(c.reports.size()).c_str());
    }

    // A feed hold: "held" once at rest, naming the move it holds in and how far along; the
    // reports then stop (nothing changes); "resumed" with the same line; on to the end.
    void holdAndResumeAreReported() {
        Rig rig;
        startJob(rig);
        Collector c(rig);
        rig.send(kJob);
        QVERIFY(c.runUntil([](const Report& r) { return r.line == 2 && r.perMille > 300; }, 30000));
        rig.fw.onRxByte(protocol::kFeedHoldByte);
        QVERIFY2(c.runUntil([](const Report& r) { return r.event == protocol::kExecHeld; }, 5000), rig.hal.tx.c_str());
        const Report held = c.reports.back();
        QVERIFY2(held.line == 2 || held.line == 5, std::to_string(held.line).c_str()); // the hold may cross the corner
        double along = 0;
        QVERIFY(offSegment(held.commanded, *moveOf(held.line), &along) < 1e-3);
        QVERIFY(std::fabs(along - held.perMille / 1000.0 * length(*moveOf(held.line))) < 0.02);
        const size_t n = c.reports.size();
        c.run(2000);
        QCOMPARE(c.reports.size(), n); // held: no change, no report
        rig.fw.onRxByte(protocol::kResumeByte);
        QVERIFY(c.runUntil([](const Report& r) { return r.event == protocol::kExecResumed; }, 1000));
        QCOMPARE(c.reports.back().line, held.line);
        QVERIFY(c.runUntil([](const Report& r) { return r.line == 6 && r.perMille == protocol::kExecDone; }, 60000));
    }

    // A quick stop (M410) in move 5: "stopped" names line 5 and where along it the robot stopped
    // (line 6 was taken into the planner, never ran); later reports stay there, whatever runs
    // (M410 itself is a line), until the next count starts.
    void quickStopFreezesTheLine() {
        Rig rig;
        startJob(rig);
        Collector c(rig);
        rig.send(kJob);
        QVERIFY(c.runUntil([](const Report& r) { return r.line == 5 && r.perMille > 200; }, 60000));
        rig.send("M410\n");
        QVERIFY2(c.runUntil([](const Report& r) { return r.event == protocol::kExecStopped; }, 200),
                 rig.hal.tx.c_str());
        const Report stop = c.reports.back();
        QCOMPARE(stop.line, 5L);
        QVERIFY(stop.perMille > 200 && stop.perMille < protocol::kExecDone);
        double along = 0;
        QVERIFY(offSegment(stop.commanded, kMoves[2], &along) < 1e-3);
        QVERIFY2(std::fabs(along - stop.perMille / 1000.0 * length(kMoves[2])) < 0.05, std::to_string(along).c_str());
        c.run(1000);
        for (size_t i = 0; i < c.reports.size(); ++i)
            if (c.reports[i].tick > stop.tick)
                QVERIFY2(c.reports[i].line == 5 && c.reports[i].perMille == stop.perMille, std::to_string(i).c_str());
        rig.send("M280 P0 S10\n");
        c.run(500);
        QVERIFY2(c.reports.back().line == 5 && c.reports.back().perMille == stop.perMille, rig.hal.tx.c_str());
        // A new count starts afresh.
        rig.send("M1108 S0\nM1108 S1 T8\nM280 P0 S20\n");
        QVERIFY2(
            c.runUntil([](const Report& r) { return r.tag == 8 && r.line == 1 && r.perMille == protocol::kExecDone; },
                       1000),
            rig.hal.tx.substr(rig.hal.tx.size() - 300).c_str());
    }

    // An emergency stop (M112) in move 1: "alarm" with line 1 and where along it.
    void emergencyStopNamesTheLine() {
        Rig rig;
        startJob(rig);
        Collector c(rig);
        rig.send(kJob);
        QVERIFY(c.runUntil([](const Report& r) { return r.line == 1 && r.perMille > 400; }, 30000));
        rig.send("M112\n");
        QVERIFY2(c.runUntil([](const Report& r) { return r.event == protocol::kExecAlarm; }, 200), rig.hal.tx.c_str());
        const Report stop = c.reports.back();
        QCOMPARE(stop.line, 1L);
        double along = 0;
        QVERIFY(offSegment(stop.commanded, kMoves[0], &along) < 1e-3);
        QVERIFY(std::fabs(along - stop.perMille / 1000.0 * length(kMoves[0])) < 0.05);
        // The report comes right after the alarm's own lines.
        QVERIFY2(rig.hal.tx.find("//action:alarm ESTOP\necho:exec T7 J1 P") != std::string::npos, rig.hal.tx.c_str());
    }

    // A slow serial line (1 byte a ms, ~10 kBd): the reports never hold command answers back: a
    // 40-line job streamed against its oks gets every ok, and each report left the room answers keep.
    void reportsLeaveRoomForAnswers() {
        Rig rig;
        startJob(rig);
        rig.hal.txBytesPerMs = 1;
        std::string job;
        for (int i = 0; i < 40; ++i)
            job += std::string("G1 X") + (i % 2 ? "-10" : "-20") + " Y" + std::to_string(i % 5) + " Z250 F3000\n";
        Collector c(rig);
        rig.send(job);
        QVERIFY(c.runUntil([](const Report& r) { return r.line == 40 && r.perMille == protocol::kExecDone; }, 120000));
        size_t oks = 0, p = 0;
        while ((p = rig.hal.tx.find("\nok N", p)) != std::string::npos) {
            ++oks;
            ++p;
        }
        QVERIFY2(oks >= 40, std::to_string(oks).c_str());
        QVERIFY(c.reports.size() >= 5);
    }
};

QTEST_APPLESS_MAIN(TstExecReport)
#include "tst_exec_report.moc"
