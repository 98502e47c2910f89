// Tests of the firmware's line input on the small test board: full receive ring, control bytes, noise, bare lines,
// escaped echoes.
//
// The rule under test (docs/protocol.md, Link and Replies): a line is either stored whole and run
// once, or refused with an Error (and a Resend when the host numbers its lines) and its ok; a stop
// flushes only the lines received before it.
#include <QtTest>

#include <random>
#include <string>
#include <vector>

#include "core/portable/crc16.h"
#include "test_hal.h"

using delta::fw::Firmware;
using delta::fw::test::Rig;

namespace {

std::string numbered(int n, const std::string& cmd) {
    std::string body = "N" + std::to_string(n) + " " + cmd;
    return body + "*" + std::to_string(delta::portable::xorChecksum(body.data(), body.size()));
}

bool contains(const std::string& s, const char* what) {
    return s.find(what) != std::string::npos;
}

// The lines of s (without their '\n').
std::vector<std::string> linesOf(const std::string& s) {
    std::vector<std::string> out;
    size_t p = 0;
    while (p < s.size()) {
        const size_t e = s.find('\n', p);
        if (e == std::string::npos)
            break;
        out.push_back(s.substr(p, e - p));
        p = e + 1;
    }
    return out;
}

int countOks(const std::string& s) {
    int n = 0;
    for (const std::string& l : linesOf(s))
        if (l.rfind("ok", 0) == 0)
            ++n;
    return n;
}

// Runs until the firmware has written nothing for `quietMs` (or `limitMs` passed).
void runUntilQuiet(Rig& rig, int quietMs, int limitMs) {
    size_t size = rig.hal.tx.size();
    int quiet = 0;
    for (int i = 0; i < limitMs && quiet < quietMs; ++i) {
        rig.tickOnce();
        if (rig.hal.tx.size() == size) {
            ++quiet;
        } else {
            quiet = 0;
            size = rig.hal.tx.size();
        }
    }
}

// A host that numbers its lines, one in flight: it sends line n, reads the replies up to its ok,
// and goes on with the number of a Resend when one came (as Marlin senders do). Returns the
// replies to each line as accepted (the text before its ok), or stops at `limit` sends.
struct NumberingHost {
    Rig& rig;
    std::vector<std::string> replies; // per command, the output that came with its accepted ok
    int sends = 0;

    // commands[0] goes as N<first>, and so on.
    bool run(const std::vector<std::string>& commands, int first, int limit) {
        replies.assign(commands.size(), std::string());
        int n = first;
        while (n < first + static_cast<int>(commands.size())) {
            if (++sends > limit)
                return false;
            const size_t from = rig.hal.tx.size();
            rig.send(numbered(n, commands[static_cast<size_t>(n - first)]) + "\n");
            for (int i = 0; i < 5000 && !rig.hasOk(from); ++i)
                rig.tickOnce();
            const std::string out = rig.hal.tx.substr(from);
            if (!rig.hasOk(from))
                return false;
            const size_t resend = out.find("Resend: ");
            if (resend != std::string::npos) {
                n = std::stoi(out.substr(resend + 8));
                continue;
            }
            replies[static_cast<size_t>(n - first)] = out;
            ++n;
        }
        return true;
    }
};

} // namespace

class TstLineInput : public QObject {
    Q_OBJECT
private slots:
    void fullRingThenStopSwallowsNothingLater() {
        // The dwell holds the queue; four lines fill the command buffer, 2000 blank lines overflow
        // the receive ring, then the jog-cancel byte: only the four lines received before it are
        // flushed; every line after it runs.
        Rig rig;
        rig.send("G4 P2000\n");
        rig.run(3);
        std::string before;
        for (int k = 1; k <= 4; ++k)
            before += "M280 P0 S" + std::to_string(k) + "\n";
        rig.send(before);
        rig.run(3);
        rig.send(std::string(2000, '\n'));
        rig.fw.onRxByte(0x85);
        rig.run(20);
        rig.hal.executed.clear();
        const size_t from = rig.hal.tx.size();
        std::vector<std::string> after;
        for (int k = 10; k < 40; ++k) {
            after.push_back("M280 P0 S" + std::to_string(k));
            rig.send(after.back() + "\n");
            rig.run(2);
        }
        runUntilQuiet(rig, 200, 5000);
        QCOMPARE(rig.hal.executed, after);
        const std::string out = rig.hal.tx.substr(from);
        QVERIFY2(!contains(out, "Error"), out.c_str());
        QCOMPARE(countOks(out), 30);
        QCOMPARE(rig.hal.servoUs, uint16_t(544 + 39 * (2400 - 544) / 180.0 + 0.5));
    }

    void overflowingLinesAreRefusedWholeAndResent() {
        // A numbering host floods the ring while a dwell holds the queue: the lines that did not
        // fit (the one cut at the edge among them) are each refused with a Resend, none runs in
        // part, and after the resends every line has run exactly once, in order.
        Rig rig;
        QVERIFY(contains(rig.command(numbered(0, "M110 N0")), "ok N0 "));
        rig.hal.executed.clear();
        rig.send(numbered(1, "G4 P300") + "\n");
        rig.run(3);
        std::vector<std::string> cmds{"G4 P300"};
        std::string burst;
        for (int n = 2; n <= 120; ++n) {
            cmds.push_back("M280 P0 S" + std::to_string(n));
            burst += numbered(n, cmds.back()) + "\n";
        }
        QVERIFY(burst.size() > 2 * Firmware::kRxBufferBytes);
        const size_t from = rig.hal.tx.size();
        rig.send(burst);
        runUntilQuiet(rig, 1000, 10000); // (the dwell is silent for 300 ms)
        const std::string out = rig.hal.tx.substr(from);
        // One answer per line sent: 119 oks, and the dwell's.
        QCOMPARE(countOks(out), 120);
        const size_t resend = out.find("Resend: ");
        QVERIFY2(resend != std::string::npos, out.c_str());
        const int first = std::stoi(out.substr(resend + 8));
        QVERIFY(first > 10 && first < 120);
        QVERIFY(contains(out, ("Error:receive buffer overflow: line lost, Last Line: " + std::to_string(first - 1) +
                               "\nResend: " + std::to_string(first) + "\n")
                                  .c_str()));
        // What ran is exactly the lines before the first lost one.
        QCOMPARE(rig.hal.executed, std::vector<std::string>(cmds.begin(), cmds.begin() + (first - 1)));
        // The host resends from there.
        NumberingHost host{rig, {}, 0};
        QVERIFY(host.run(std::vector<std::string>(cmds.begin() + (first - 1), cmds.end()), first, 1000));
        QCOMPARE(rig.hal.executed, cmds);
    }

    void controlBytesAreFramingErrors() {
        Rig rig;
        QVERIFY(rig.home());
        QVERIFY(contains(rig.command("G1 X0 Y0 Z150"), "ok N0"));
        QVERIFY(contains(rig.command("M400", 60000), "ok N0"));
        rig.hal.executed.clear();
        // A NUL inside a line: refused whole (it must not run as "G1").
        QCOMPARE(rig.command(std::string("G1\0 X10", 7)),
                 std::string("Error:control byte in line \\x00, Last Line: 0\nok N0 P8 B4\n"));
        // A line that starts with NULs gets its one answer.
        QCOMPARE(rig.command(std::string("\0\0M114", 6)),
                 std::string("Error:control byte in line \\x00, Last Line: 0\nok N0 P8 B4\n"));
        QCOMPARE(rig.command("M280 P0 S10\x1b"),
                 std::string("Error:control byte in line \\x1B, Last Line: 0\nok N0 P8 B4\n"));
        QCOMPARE(rig.command("M280 P0 S10\x7f"),
                 std::string("Error:control byte in line \\x7F, Last Line: 0\nok N0 P8 B4\n"));
        QCOMPARE(rig.command("M280 P0 S10\x01"),
                 std::string("Error:control byte in line \\x01, Last Line: 0\nok N0 P8 B4\n"));
        QVERIFY(rig.hal.executed.empty());
        for (int i = 0; i < 500; ++i)
            rig.tickOnce();
        QVERIFY(std::fabs(rig.fw.commanded(0)) < 1e-3f);
        // A tab is a space.
        QCOMPARE(rig.command("M280\tP0\tS10"), std::string("ok N0 P8 B4\n"));
        // Numbered: refused with a Resend, then the line runs once.
        QVERIFY(contains(rig.command(numbered(0, "M110 N0")), "ok N0 "));
        std::string damaged = numbered(1, "M280 P0 S20");
        damaged[3] = '\0';
        QCOMPARE(rig.command(damaged),
                 std::string("Error:control byte in line \\x00, Last Line: 0\nResend: 1\nok N0 P8 B4\n"));
        QVERIFY(contains(rig.command(numbered(1, "M280 P0 S20")), "ok N1 "));
        QCOMPARE(rig.hal.executed, (std::vector<std::string>{"M280\tP0\tS10", "M110 N0", "M280 P0 S20"}));
    }

    void errorLinesEscapeNonTextBytes() {
        // A host drops a reply line with a byte that is not text: the firmware's echo of a line
        // shows such bytes as \xHH.
        Rig rig;
        const std::string out = rig.command("G1 X\xc3\xa9");
        QCOMPARE(out,
                 std::string("Error:malformed command \"G1 X\\xC3\\xA9\": bad character at '\\xC3'\nok N0 P8 B4\n"));
        QCOMPARE(rig.command("G1 X1 \\"),
                 std::string("Error:malformed command \"G1 X1 \\x5C\": bad character at '\\x5C'\nok N0 P8 B4\n"));
        for (unsigned char c : rig.hal.tx)
            QVERIFY2(c == '\n' || (c >= 0x20 && c < 0x7F), rig.hal.tx.c_str());
    }

    void bareLinesRefusedOnceTheHostNumbers() {
        Rig rig;
        // A plain sender that never numbers: bare lines run.
        QCOMPARE(rig.command("M280 P0 S1"), std::string("ok N0 P8 B4\n"));
        QVERIFY(!rig.fw.strongFraming());
        QVERIFY(contains(rig.command(numbered(0, "M110 N0")), "ok N0 "));
        QVERIFY(contains(rig.command(numbered(1, "M280 P0 S2")), "ok N1 "));
        rig.hal.executed.clear();
        // Now bare lines are refused with a Resend (a damaged numbered line must not run) ...
        QCOMPARE(
            rig.command("M280 P0 S3"),
            std::string(
                "Error:line number required (this host numbers its lines), Last Line: 1\nResend: 2\nok N1 P8 B4\n"));
        // ... such as the tail of a line split by a '\n' flipped into it.
        const std::string split = numbered(2, "M280 P0 S23");
        const size_t star = split.find('*');
        const std::string out = rig.command(split.substr(0, star - 2) + "\n" + split.substr(star - 2));
        QVERIFY2(contains(out, "Error:No Checksum with line number, Last Line: 1\nResend: 2\n"), out.c_str());
        QVERIFY2(contains(out, "Error:No Line Number with checksum, Last Line: 1\nResend: 2\n"), out.c_str());
        QCOMPARE(
            rig.command("23"),
            std::string(
                "Error:line number required (this host numbers its lines), Last Line: 1\nResend: 2\nok N1 P8 B4\n"));
        QVERIFY(rig.hal.executed.empty());
        // The stops and M108 are taken bare (the receive interrupt acted on them already).
        QCOMPARE(rig.command("M108"), std::string("ok N1 P8 B4\n"));
        QCOMPARE(rig.command("M410"), std::string("//action:cancel\nok N1 P8 B4\n"));
        QVERIFY(contains(rig.command(numbered(2, "M280 P0 S4")), "ok N2 "));
        // A bare M110 starts over without numbering: bare lines run again.
        QCOMPARE(rig.command("M110 N0"), std::string("ok N0 P8 B4\n"));
        QCOMPARE(rig.command("M280 P0 S5"), std::string("ok N0 P8 B4\n"));
        QCOMPARE(rig.hal.executed, (std::vector<std::string>{"M108", "M410", "M280 P0 S4", "M110 N0", "M280 P0 S5"}));
        // M1100 S0 (back to plain framing) ends numbering as well.
        QVERIFY(contains(rig.command(numbered(1, "M1100 S0")), "ok N1 "));
        QCOMPARE(rig.command("M280 P0 S6"), std::string("ok N1 P8 B4\n"));
    }

    void tenMegabytesOfRandomBytesThenValidLines() {
        // Noise on the line, 256 bytes a tick (a pty's pace), faster than the firmware can answer
        // on a 64 bytes/ms line: the ring overflows again and again, stops and control bytes come
        // at random. Afterwards a numbering host's lines are each answered as themselves and run once.
        Rig rig;
        rig.hal.txBytesPerMs = 64;
        std::mt19937 rng(14);
        std::uniform_int_distribution<int> byte(0, 255);
        const size_t total = size_t(10) << 20;
        long lost = 0, stops = 0, refused = 0;
        auto tally = [&] {
            for (const std::string& l : linesOf(rig.hal.tx)) {
                lost += contains(l, "line lost");
                stops += l == "//action:cancel";
                refused += l.rfind("Error:", 0) == 0;
            }
            rig.hal.tx.clear();
        };
        for (size_t sent = 0; sent < total; sent += 256) {
            for (int i = 0; i < 256; ++i)
                rig.fw.onRxByte(static_cast<uint8_t>(byte(rng)));
            rig.tickOnce();
            if (rig.hal.tx.size() > (size_t(1) << 20))
                tally();
        }
        // End the last noisy line, stop whatever the noise started, clear an alarm it raised.
        rig.send("\nM410\n");
        runUntilQuiet(rig, 500, 600000);
        rig.command("M999");
        runUntilQuiet(rig, 200, 10000);
        tally();
        QCOMPARE(rig.fw.alarm(), delta::portable::protocol::Alarm::None);
        rig.hal.executed.clear();
        std::vector<std::string> cmds{"M110 N0"};
        for (int k = 1; k <= 300; ++k) {
            if (k % 50 == 0)
                cmds.push_back("M114");
            else if (k % 77 == 0)
                cmds.push_back("M115");
            else if (k % 13 == 0)
                cmds.push_back("G4 P1");
            else
                cmds.push_back("M280 P0 S" + std::to_string(k % 181));
        }
        NumberingHost host{rig, {}, 0};
        QVERIFY(host.run(cmds, 0, 2000));
        QCOMPARE(host.sends, static_cast<int>(cmds.size())); // no line needed a resend
        QCOMPARE(rig.hal.executed, cmds);
        for (size_t i = 0; i < cmds.size(); ++i) {
            const std::string& r = host.replies[i];
            const std::string ok = "ok N" + std::to_string(i) + " P";
            QVERIFY2(r.rfind(ok) != std::string::npos && !contains(r, "Error"), r.c_str());
            if (cmds[i] == "M114")
                QVERIFY2(r.rfind("X:", 0) == 0 && contains(r, " Count A:"), r.c_str());
            if (cmds[i] == "M115")
                QVERIFY2(r.rfind("FIRMWARE_NAME:DeltaStudio", 0) == 0 && contains(r, "\nCap:RX_BUFFER:"), r.c_str());
        }
        qInfo("noise: %ld lines refused, %ld of them lost to a full ring; %ld stops", refused, lost, stops);
        QVERIFY(lost > 1000 && stops > 1000); // the noise did overflow the ring and stop the firmware
    }
};

QTEST_GUILESS_MAIN(TstLineInput)
#include "tst_line_input.moc"
