// The trace's share of the wire (M1109 at 200 Hz) against a job streamed flat out: the simulated robot (the host
// build of the firmware, deltasim's core) with its serial line paced at 115 200 and 250 000 Bd, a host that keeps
// as many lines in flight as DeltaStudio's client (half of Cap:RX_BUFFER unconfirmed), lines that need no motion
// (so the wire, not the robot, sets the pace: the worst case for the trace). The job's efficiency (its bytes over
// the time to its last ok, as a share of baud/10) with the trace is at least 90 % of that without it.
#include <QtTest>

#include <cmath>
#include <cstdio>
#include <deque>
#include <string>

#include "core/portable/crc16.h"
#include "core/portable/protocol.h"
#include "firmware/core/firmware.h"
#include "firmware/sim/simulated_robot.h"

namespace protocol = delta::portable::protocol;

namespace {

struct Run {
    double seconds = 0;    // simulated time from the first line to the last ok
    double efficiency = 0; // job bytes / seconds / (baud / 10)
    long samples = 0;      // TR lines received meanwhile
    long lost = 0;         // gaps in their numbers
    double replyShare = 0; // firmware -> host bytes meanwhile, as a share of baud/10
    bool ok = false;
};

class Host {
public:
    explicit Host(delta::sim::SimulatedRobot& robot) : robot_(robot) {}
    // One ms of simulated time; the lines that crossed the wire are split off into `lines`.
    void step() {
        robot_.advance(0.001);
        const std::string got = robot_.readAll();
        bytesIn += got.size();
        pending_ += got;
        size_t e;
        while ((e = pending_.find('\n')) != std::string::npos) {
            lines.push_back(pending_.substr(0, e));
            pending_.erase(0, e + 1);
        }
    }
    std::deque<std::string> lines;
    size_t bytesIn = 0; // bytes that crossed the wire to the host

private:
    delta::sim::SimulatedRobot& robot_;
    std::string pending_;
};

// Streams `count` gripper lines (no planner: they run as fast as they arrive) with at most `window`
// unconfirmed bytes, traced at traceHz (0: not), plain or in CRC framing (N<n> ...^<CRC>, as
// DeltaStudio's client), and measures it.
Run stream(double baud, int count, int traceHz, bool crc) {
    delta::sim::SimConfig config;
    config.hal.baud = baud;
    config.instantMotion = true;
    delta::sim::SimulatedRobot robot(config);
    Host host(robot);
    Run run;
    // Homed and at the drawing height first, so that the samples carry counts of five digits (their
    // length on the wire at work).
    robot.write("G28\nG1 X0 Y0 Z0 F3000\nM400\n");
    int setupOks = 0;
    for (int i = 0; i < 300000 && setupOks < 3; ++i) {
        host.step();
        while (!host.lines.empty()) {
            setupOks += host.lines.front().rfind("ok", 0) == 0;
            host.lines.pop_front();
        }
    }
    if (setupOks < 3)
        return run;
    const size_t window = (delta::fw::Firmware::kRxBufferBytes + 1) / 2;
    if (traceHz > 0)
        robot.write("M1109 S" + std::to_string(traceHz) + "\n");
    if (crc) // (after it: in CRC framing a plain line is refused)
        robot.write("M1100 S1\n");
    for (int i = 0; i < 100; ++i)
        host.step();
    host.lines.clear();
    const size_t in0 = host.bytesIn;
    std::deque<size_t> inFlight; // bytes of each unconfirmed line, oldest first
    size_t unconfirmed = 0, jobBytes = 0;
    int sent = 0, oks = 0, lastSeq = -1;
    const double t0 = robot.timeS();
    for (int ms = 0; ms < 600000 && oks < count; ++ms) {
        while (sent < count) {
            char line[80];
            if (crc) {
                char body[64];
                std::snprintf(body, sizeof body, "N%d M280 P0 S%.12f", sent + 1, 90 + 40 * std::sin(0.01 * sent));
                const size_t b = std::char_traits<char>::length(body);
                std::snprintf(line, sizeof line, "%s^%04X\n", body, delta::portable::crc16Ccitt(body, b));
            } else {
                std::snprintf(line, sizeof line, "M280 P0 S%.12f\n", 90 + 40 * std::sin(0.01 * sent));
            }
            const size_t n = std::char_traits<char>::length(line);
            if (unconfirmed + n > window || robot.writeRoom() < n)
                break;
            robot.write(line);
            inFlight.push_back(n);
            unconfirmed += n;
            jobBytes += n;
            ++sent;
        }
        host.step();
        while (!host.lines.empty()) {
            const std::string l = host.lines.front();
            host.lines.pop_front();
            if (l.rfind("ok", 0) == 0 && !inFlight.empty()) {
                unconfirmed -= inFlight.front();
                inFlight.pop_front();
                ++oks;
            } else if (l.rfind(protocol::kTracePrefix, 0) == 0 && l.size() > 4) {
                const int seq = std::stoi(l.substr(2, 2), nullptr, 16);
                if (lastSeq >= 0)
                    run.lost += (seq - lastSeq - 1 + 256) % 256;
                lastSeq = seq;
                ++run.samples;
            } else if (l.rfind("Error", 0) == 0) {
                return run;
            }
        }
    }
    run.seconds = robot.timeS() - t0;
    run.efficiency = static_cast<double>(jobBytes) / run.seconds / (baud / 10.0);
    run.replyShare = static_cast<double>(host.bytesIn - in0) / run.seconds / (baud / 10.0);
    run.ok = oks == count;
    return run;
}

} // namespace

class TstTraceWire : public QObject {
    Q_OBJECT
private slots:
    void jobStreamsAtNinetyPercentWithTheTrace_data() {
        QTest::addColumn<double>("baud");
        QTest::addColumn<bool>("crc");
        QTest::newRow("115200 plain") << 115200.0 << false;
        QTest::newRow("115200 CRC") << 115200.0 << true;
        QTest::newRow("250000 plain") << 250000.0 << false;
        QTest::newRow("250000 CRC") << 250000.0 << true;
    }
    void jobStreamsAtNinetyPercentWithTheTrace() {
        QFETCH(double, baud);
        QFETCH(bool, crc);
        const int lines = 600;
        const Run plain = stream(baud, lines, 0, crc);
        const Run traced = stream(baud, lines, protocol::kTraceMaxHz, crc);
        QVERIFY(plain.ok && traced.ok);
        QCOMPARE(plain.samples, 0L);
        const double ratio = traced.efficiency / plain.efficiency;
        const double expected = traced.seconds * protocol::kTraceMaxHz;
        qInfo(
            "%.0f Bd%s: untraced %.1f %% of the wire (%.3f s), traced at 200 Hz %.1f %% (%.3f s): %.1f %% of untraced; "
            "%ld samples received of ~%.0f, %ld lost; firmware -> host %.1f %% of the wire untraced, %.1f %% traced",
            baud, crc ? " CRC" : "", 100 * plain.efficiency, plain.seconds, 100 * traced.efficiency, traced.seconds,
            100 * ratio, traced.samples, expected, traced.lost, 100 * plain.replyShare, 100 * traced.replyShare);
        QVERIFY2(ratio >= 0.9, qPrintable(QString::number(ratio)));
        QVERIFY(traced.samples > 0.5 * expected); // the trace ran meanwhile
    }
};

QTEST_APPLESS_MAIN(TstTraceWire)
#include "tst_trace_wire.moc"
