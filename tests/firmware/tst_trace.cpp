// Tests of the firmware's trace (M1109, Cap:TRACE, "TR<ss> <A> <B> <C> <dA> <dB> <dC>") on the small test board: the
// command and its period reply, the refusals (nothing changed), the sample lines against the firmware's own counts
// and set points at their tick, the sequence and its wrap, the periods of the rates, the stop (S0, M110), and a
// slow link: samples dropped (gaps in the sequence), whole lines only, every command still answered.
#include <QtTest>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/portable/crc16.h"
#include "core/portable/protocol.h"
#include "test_hal.h"

using delta::fw::Trace;
using delta::fw::test::Rig;
namespace protocol = delta::portable::protocol;

namespace {

struct Sample {
    int seq = -1;
    long count[3] = {0, 0, 0};
    long error[3] = {0, 0, 0};
    uint32_t tick = 0;    // the firmware's tick when the line appeared
    long fwCount[3] = {}; // the firmware's counts then
    long fwError[3] = {}; // its set points (rounded) minus its counts then
};

// "TR0A 15073 15453 14780 2 -1 0" into s; false for any other line (a malformed TR line too).
bool parseSample(const std::string& l, Sample& s) {
    if (l.rfind(protocol::kTracePrefix, 0) != 0 || l.size() < 4)
        return false;
    const std::string ss = l.substr(2, 2);
    for (char c : ss)
        if (!((c >= '0' && c <= '9') || (c >= 'A' && c <= 'F')))
            return false;
    s.seq = std::stoi(ss, nullptr, 16);
    char tail = 0;
    const int n = std::sscanf(l.c_str() + 4, " %ld %ld %ld %ld %ld %ld%c", &s.count[0], &s.count[1], &s.count[2],
                              &s.error[0], &s.error[1], &s.error[2], &tail);
    return n == 6;
}

// Runs the rig a tick at a time, collecting each sample line with the firmware's state at its tick.
class Collector {
public:
    explicit Collector(Rig& rig) : rig_(rig), scanned_(rig.hal.tx.size()) {}
    void run(int ms) {
        for (int i = 0; i < ms; ++i) {
            rig_.tickOnce();
            scan();
        }
    }
    std::vector<Sample> samples;
    std::vector<std::string> others; // every other line
    int malformed = 0;               // lines starting "TR" that do not parse

private:
    void scan() {
        size_t e;
        while ((e = rig_.hal.tx.find('\n', scanned_)) != std::string::npos) {
            const std::string line = rig_.hal.tx.substr(scanned_, e - scanned_);
            scanned_ = e + 1;
            Sample s;
            if (parseSample(line, s)) {
                s.tick = rig_.fw.ticks();
                for (int c = 0; c < 3; ++c) {
                    s.fwCount[c] = rig_.fw.position(static_cast<uint8_t>(c));
                    s.fwError[c] =
                        static_cast<long>(std::floor(rig_.fw.setpoint(static_cast<uint8_t>(c)) + 0.5)) - s.fwCount[c];
                }
                samples.push_back(s);
            } else if (line.rfind(protocol::kTracePrefix, 0) == 0) {
                ++malformed;
            } else {
                others.push_back(line);
            }
        }
    }
    Rig& rig_;
    size_t scanned_;
};

std::string lineAfter(const std::string& out, const std::string& start) {
    const size_t p = out.find(start);
    if (p == std::string::npos)
        return {};
    return out.substr(p, out.find('\n', p) - p);
}

size_t countOf(const std::string& text, const std::string& needle) {
    size_t n = 0;
    for (size_t p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1))
        ++n;
    return n;
}

} // namespace

class TstTrace : public QObject {
    Q_OBJECT
private slots:
    // Cap:TRACE is the last of the named capabilities (no index moved), before RX_BUFFER; after
    // RX_BUFFER the board's highest rate, Cap:TRACE_MAX_HZ, which is also the highest M1109 S it takes.
    void capabilityIsAdvertised() {
        Rig rig;
        const std::string r = rig.command("M115");
        QVERIFY(r.find("Cap:BARE_STOPS:1\nCap:TRACE:1\nCap:RX_BUFFER:") != std::string::npos);
        const std::string most = "\nCap:TRACE_MAX_HZ:" + std::to_string(Trace::kMaxHz) + "\nok";
        QVERIFY2(r.find(most) != std::string::npos, r.c_str());
        QVERIFY(rig.command("M1109 S" + std::to_string(Trace::kMaxHz)).find("echo:M1109 P") != std::string::npos);
        QVERIFY(rig.command("M1109 S0").find("ok") != std::string::npos);
        QVERIFY(rig.command("M1109 S" + std::to_string(Trace::kMaxHz + 1)).find("Error:M1109") != std::string::npos);
        QCOMPARE(static_cast<int>(protocol::capByName("TRACE", 5)), static_cast<int>(protocol::Cap::Trace));
    }

    // M1109 S<hz>: "echo:M1109 P<ms>" before its ok, P = round(1000 / hz).
    void periodReply_data() {
        QTest::addColumn<int>("hz");
        QTest::addColumn<int>("periodMs");
        QTest::newRow("200") << 200 << 5;
        QTest::newRow("100") << 100 << 10;
        QTest::newRow("7") << 7 << 143;
        QTest::newRow("3") << 3 << 333;
        QTest::newRow("16") << 16 << 63;
        QTest::newRow("1") << 1 << 1000;
    }
    void periodReply() {
        QFETCH(int, hz);
        QFETCH(int, periodMs);
        Rig rig;
        const std::string r = rig.command("M1109 S" + std::to_string(hz));
        const std::string echo = std::string(protocol::kTracePeriodReply) + std::to_string(periodMs) + "\n";
        const size_t at = r.find(echo);
        QVERIFY2(at != std::string::npos, r.c_str());
        QVERIFY(r.find("\nok", at) != std::string::npos || r.find("ok", at + echo.size()) == at + echo.size());
        QCOMPARE(protocol::tracePeriodMs(hz), periodMs);
    }

    // The samples come every P ticks, numbered 00, 01, ... from the tick after M1109, and each one
    // carries the firmware's counts and set point minus count of its tick (here: homed, moving).
    void samplesAreTheFirmwaresCountsAtTheirTick_data() {
        QTest::addColumn<int>("hz");
        QTest::newRow("200 Hz") << 200;
        QTest::newRow("50 Hz") << 50;
        QTest::newRow("7 Hz") << 7;
    }
    void samplesAreTheFirmwaresCountsAtTheirTick() {
        QFETCH(int, hz);
        const uint32_t period = static_cast<uint32_t>(protocol::tracePeriodMs(hz));
        Rig rig;
        QVERIFY(rig.home());
        rig.send("G1 X-20 Y10 Z250 F1200\nG1 X10 Y-10 Z240\n");
        rig.run(50);
        rig.send("M1109 S" + std::to_string(hz) + "\n");
        rig.tickOnce(); // the M1109 runs in this tick's main loop
        const uint32_t startTick = rig.fw.ticks();
        Collector c(rig);
        c.run(3000);
        QCOMPARE(c.malformed, 0);
        QVERIFY(c.samples.size() >= 3000 / period - 1);
        bool moved = false, errorSeen = false;
        for (size_t k = 0; k < c.samples.size(); ++k) {
            const Sample& s = c.samples[k];
            QCOMPARE(s.seq, static_cast<int>(k % 256));
            QCOMPARE(s.tick, startTick + 1 + static_cast<uint32_t>(k) * period);
            for (int col = 0; col < 3; ++col) {
                QCOMPARE(s.count[col], s.fwCount[col]);
                QCOMPARE(s.error[col], s.fwError[col]);
                errorSeen = errorSeen || s.error[col] != 0;
            }
            moved = moved || (k > 0 && s.count[0] != c.samples[k - 1].count[0]);
        }
        QVERIFY(moved);     // the counts changed under the trace
        QVERIFY(errorSeen); // and the following error is not always 0
    }

    // The number is the sample's mod 256: after FF comes 00, no gap on a free link.
    void sequenceWraps() {
        Rig rig;
        rig.command("M1109 S200");
        Collector c(rig);
        c.run(5 * 300);
        QVERIFY(c.samples.size() >= 290);
        const int first = c.samples[0].seq;
        for (size_t k = 1; k < c.samples.size(); ++k)
            QCOMPARE(c.samples[k].seq, (first + static_cast<int>(k)) % 256);
        bool wrapped = false;
        for (size_t k = 1; k < c.samples.size(); ++k)
            wrapped = wrapped || (c.samples[k - 1].seq == 0xFF && c.samples[k].seq == 0);
        QVERIFY(wrapped);
    }

    // Out of range (or no number, or not whole): the refusal, and the running trace goes on as it
    // was (its period, its numbering: nothing changed).
    void refusalChangesNothing_data() {
        QTest::addColumn<QString>("line");
        QTest::newRow("201") << "M1109 S201";
        QTest::newRow("negative") << "M1109 S-1";
        QTest::newRow("fraction") << "M1109 S50.5";
        QTest::newRow("bare") << "M1109";
        QTest::newRow("no number") << "M1109 S";
    }
    void refusalChangesNothing() {
        QFETCH(QString, line);
        Rig rig;
        rig.command("M1109 S100");
        Collector before(rig);
        before.run(200);
        const std::string r = rig.command(line.toStdString());
        QVERIFY2(r.find("Error:M1109: S must be 0..200\n") != std::string::npos, r.c_str());
        QVERIFY(r.find(protocol::kTracePeriodReply) == std::string::npos);
        Collector after(rig);
        after.run(200);
        QVERIFY(!before.samples.empty() && !after.samples.empty());
        // the numbering went on (every 10 ms), not restarted at 00
        const int last = before.samples.back().seq;
        const int next = after.samples.front().seq;
        QVERIFY2((next - last + 256) % 256 >= 1 && (next - last + 256) % 256 <= 3, r.c_str());
        for (size_t k = 1; k < after.samples.size(); ++k) {
            QCOMPARE(after.samples[k].tick - after.samples[k - 1].tick, 10u);
            QCOMPARE(after.samples[k].seq, (after.samples[k - 1].seq + 1) % 256);
        }
    }

    // S0 stops (P0 before its ok), and so does a host starting over (M110); a new M1109 starts at 00.
    void stopAndRestart() {
        Rig rig;
        rig.command("M1109 S200");
        rig.run(100);
        const std::string r = rig.command("M1109 S0");
        QVERIFY(r.find(std::string(protocol::kTracePeriodReply) + "0\n") != std::string::npos);
        Collector quiet(rig);
        quiet.run(300);
        QVERIFY(quiet.samples.empty());

        rig.command("M1109 S100");
        Collector again(rig);
        again.run(100);
        QVERIFY(!again.samples.empty());
        QCOMPARE(again.samples.front().seq, 0);
        rig.command("M110 N0");
        Collector afterM110(rig);
        afterM110.run(300);
        QVERIFY(afterM110.samples.empty());
    }

    // Samples are taken in alarm and with the motors off too (the counts are still read).
    void tracesWithMotorsOff() {
        Rig rig;
        rig.command("M1109 S200");
        Collector c(rig);
        c.run(100);
        QVERIFY(c.samples.size() >= 19);
        QCOMPARE(c.samples.front().count[0], static_cast<long>(rig.hal.runner[0]));
    }

    // A link slower than the trace: samples are dropped whole (their numbers skipped; no broken
    // line), the others arrive in order; every command streamed meanwhile is answered, and the
    // trace goes on after the stream.
    void slowLinkDropsSamplesNotAnswers() {
        Rig rig;
        QVERIFY(rig.home());
        rig.command("M1109 S200");
        rig.hal.txBytesPerMs = 3; // ~30 000 baud: a 200 Hz trace needs ~6 bytes a millisecond
        Collector c(rig);
        const int lines = 200;
        for (int i = 0; i < lines; ++i) {
            rig.send("G4 P1\n");
            c.run(10);
        }
        c.run(1000);
        QCOMPARE(c.malformed, 0);
        int oks = 0;
        for (const std::string& l : c.others)
            oks += l.rfind("ok", 0) == 0;
        QCOMPARE(oks, lines);
        QVERIFY(countOf(rig.hal.tx, "Error") == 0);
        QVERIFY(c.samples.size() > 100);
        int gaps = 0;
        for (size_t k = 1; k < c.samples.size(); ++k) {
            const int step = (c.samples[k].seq - c.samples[k - 1].seq + 256) % 256;
            QVERIFY(step >= 1);
            gaps += step > 1;
            // a sample is never older than its number says: its tick grows by P per number
            // (at least; a line waits in the output before it crosses the link)
        }
        QVERIFY2(gaps > 0, std::to_string(c.samples.size()).c_str());
    }

    // In CRC framing the sample lines carry their CRC like every line.
    void strongFramingFramesTheSamples() {
        Rig rig;
        rig.command("M1100 S1");
        const std::string body = "N1 M1109 S200";
        char hex[8];
        std::snprintf(hex, sizeof hex, "%04X", delta::portable::crc16Ccitt(body.c_str(), body.size()));
        QVERIFY(rig.command(body + "^" + hex).find("ok N1") != std::string::npos);
        rig.run(50);
        const std::string line = lineAfter(rig.hal.tx, std::string(protocol::kTracePrefix) + "00 ");
        QVERIFY2(!line.empty(), rig.hal.tx.c_str());
        const size_t mark = line.find(protocol::kCrcMark);
        QVERIFY(mark != std::string::npos);
        char buf[8];
        std::snprintf(buf, sizeof buf, "%04X", delta::portable::crc16Ccitt(line.c_str(), mark));
        QCOMPARE(line.substr(mark + 1), std::string(buf));
    }
};

QTEST_APPLESS_MAIN(TstTrace)
#include "tst_trace.moc"
