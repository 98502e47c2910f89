// Tests of the firmware core's wire protocol on the small test board: framing, replies, commands, errors, emergency
// bytes.
#include <QtTest>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <string>
#include <vector>

#include "core/portable/crc16.h"
#include "test_hal.h"

using delta::fw::defaultSettings;
using delta::fw::Firmware;
using delta::fw::kSettingsV1Bytes;
using delta::fw::Settings;
using delta::fw::settingsValid;
using delta::fw::test::Rig;

namespace {

std::string numbered(int n, const std::string& cmd) {
    std::string body = "N" + std::to_string(n) + " " + cmd;
    return body + "*" + std::to_string(delta::portable::xorChecksum(body.data(), body.size()));
}

std::string crcFramed(int n, const std::string& cmd) {
    std::string body = "N" + std::to_string(n) + " " + cmd;
    char hex[5];
    std::snprintf(hex, sizeof hex, "%04X", delta::portable::crc16Ccitt(body.data(), body.size()));
    return body + "^" + hex;
}

bool contains(const std::string& s, const char* what) {
    return s.find(what) != std::string::npos;
}

} // namespace

class TstProtocol : public QObject {
    Q_OBJECT
private slots:
    void bannerAndCapabilities() {
        Rig rig;
        QVERIFY(contains(rig.hal.tx, "start\n"));
        QVERIFY(contains(rig.hal.tx, "echo:DeltaStudio firmware 0.1.0 board:test protocol:1\n"));
        const std::string out = rig.command("M115");
        QVERIFY2(contains(out, "FIRMWARE_NAME:DeltaStudio 0.1.0 (board:test) SOURCE_CODE_URL:local PROTOCOL_VERSION:1 "
                               "MACHINE_TYPE:LinearDelta3 EXTRUDER_COUNT:0\n"),
                 out.c_str());
        for (const char* cap : {"Cap:ADVANCED_OK:1", "Cap:EMERGENCY_PARSER:1", "Cap:AUTOREPORT_POS:1",
                                "Cap:JOG_CANCEL_BYTE:1", "Cap:DELTA_CRC16:1", "Cap:STEP_CAPTURE:1", "Cap:AUTOTUNE:1",
                                "Cap:HALT_ON_REFUSAL:1", "Cap:AUTOTUNE_SAMPLES:1", "Cap:JOB_LINE_COUNT:1"})
            QVERIFY2(contains(out, cap), cap);
        QVERIFY(contains(out, "\nok N0 P8 B4\n"));
    }

    void receiveBufferHoldsLinesBeyondTheCommandBuffer() {
        // M115 tells a host how many bytes may wait unread; lines beyond the command buffer wait
        // there (the firmware reads no byte while no command slot is free) and all run in order.
        Rig rig;
        const std::string caps = rig.command("M115");
        const std::string rx = "Cap:RX_BUFFER:" + std::to_string(Firmware::kRxBufferBytes) + "\n";
        QVERIFY2(contains(caps, rx.c_str()), caps.c_str());
        QVERIFY(contains(rig.command(numbered(0, "M110 N0")), "ok N0 "));
        std::string burst = numbered(1, "G4 P50") + "\n";
        std::vector<std::string> expected{"G4 P50"};
        for (int n = 2; n <= 31; ++n) {
            const std::string cmd = "M280 P0 S" + std::to_string(n);
            burst += numbered(n, cmd) + "\n";
            expected.push_back(cmd);
        }
        QVERIFY(burst.size() > 4 * 20 && burst.size() <= Firmware::kRxBufferBytes);
        rig.hal.executed.clear();
        const size_t from = rig.hal.tx.size();
        rig.send(burst); // at once, as the wire delivers it while the dwell holds the queue
        rig.run(20);
        QCOMPARE(rig.hal.executed, std::vector<std::string>{"G4 P50"});
        QVERIFY(rig.runUntil("ok N31 ", 500, from));
        QCOMPARE(rig.hal.executed, expected);
        const std::string out = rig.hal.tx.substr(from);
        QVERIFY2(!contains(out, "Error") && !contains(out, "Resend"), out.c_str());
        QCOMPARE(long(std::count(out.begin(), out.end(), '\n')), 31L);
    }

    void haltOnRefusalSkipsTheLinesAfterIt() {
        // M1107 S1 (a job): after a refused line, every later one is consumed without running,
        // each with an Error and its ok, until M1107 S0/S1 or M110 (a host starting over).
        Rig rig;
        QCOMPARE(rig.command("M1107 S1"), std::string("ok N0 P8 B4\n"));
        QCOMPARE(rig.command("M280 P0 S10"), std::string("ok N0 P8 B4\n"));
        rig.hal.executed.clear();
        const size_t from = rig.hal.tx.size();
        // Refused (not homed), then two lines that would run: all three arrive at once.
        rig.send("G1 X0 Y0 Z100\nM280 P0 S20\nM280 P0 S30\n");
        rig.run(20);
        QCOMPARE(rig.hal.tx.substr(from), std::string("Error:not homed: send G28\nok N0 P8 B2\n"
                                                      "Error:skipped after a refused line (M1107)\nok N0 P8 B3\n"
                                                      "Error:skipped after a refused line (M1107)\nok N0 P8 B4\n"));
        QVERIFY(rig.hal.executed.empty());
        QCOMPARE(rig.command("M1107 S0"), std::string("ok N0 P8 B4\n"));
        QCOMPARE(rig.command("M280 P0 S40"), std::string("ok N0 P8 B4\n"));
        QCOMPARE(rig.hal.executed, (std::vector<std::string>{"M1107 S0", "M280 P0 S40"}));
        // Off (the default): a refusal stops nothing.
        QCOMPARE(rig.command("G1 X0 Y0 Z100"), std::string("Error:not homed: send G28\nok N0 P8 B4\n"));
        QCOMPARE(rig.command("M280 P0 S50"), std::string("ok N0 P8 B4\n"));
        // M110 ends a halt; a bad S is refused.
        rig.command("M1107 S1");
        rig.command("G1 X0 Y0 Z100");
        QVERIFY(contains(rig.command("M280 P0 S60"), "skipped"));
        QVERIFY(contains(rig.command("M110 N0"), "ok N0"));
        QCOMPARE(rig.command("M280 P0 S70"), std::string("ok N0 P8 B4\n"));
        QCOMPARE(rig.command("M1107 S2"), std::string("Error:M1107: S0 or S1\nok N0 P8 B4\n"));
    }

    void crc16CheckValue() { QCOMPARE(delta::portable::crc16Ccitt("123456789", 9), uint16_t(0x29B1)); }

    void numberedLinesAndResend() {
        Rig rig;
        QVERIFY(contains(rig.command(numbered(0, "M110 N0")), "ok N0 "));
        QVERIFY(contains(rig.command(numbered(1, "G90")), "ok N1 "));
        // Bad checksum: Error, Resend, ok; the line number does not advance.
        std::string bad = numbered(2, "G91");
        bad.back() = bad.back() == '0' ? '1' : '0';
        std::string out = rig.command(bad);
        QCOMPARE(out, std::string("Error:checksum mismatch, Last Line: 1\nResend: 2\nok N1 P8 B4\n"));
        // Skipped number.
        out = rig.command(numbered(4, "G91"));
        QCOMPARE(out,
                 std::string("Error:Line Number is not Last Line Number+1, Last Line: 1\nResend: 2\nok N1 P8 B4\n"));
        // A repeated line is not executed twice.
        rig.hal.executed.clear();
        out = rig.command(numbered(1, "G90"));
        QVERIFY(contains(out, "Resend: 2"));
        QVERIFY(rig.hal.executed.empty());
        // No checksum with a number.
        out = rig.command("N2 G91");
        QCOMPARE(out, std::string("Error:No Checksum with line number, Last Line: 1\nResend: 2\nok N1 P8 B4\n"));
        QVERIFY(contains(rig.command(numbered(2, "G91")), "ok N2 "));
        // M110 resets the numbering, bare or numbered with any N.
        QVERIFY(contains(rig.command("M110 N100"), "ok N100 "));
        QVERIFY(contains(rig.command(numbered(101, "G90")), "ok N101 "));
        QVERIFY(contains(rig.command(numbered(7, "M110 N7")), "ok N7 "));
    }

    void bareLinesCommentsCase() {
        Rig rig;
        rig.hal.executed.clear();
        QVERIFY(contains(rig.command("g91 ; relative"), "ok N0"));
        QVERIFY(contains(rig.command("  m114"), "X:? Y:? Z:? Count A:"));
        // Comment-only and blank lines get no reply.
        const size_t before = rig.hal.tx.size();
        rig.send("; just a comment\n\n\r\n");
        rig.run(5);
        QCOMPARE(rig.hal.tx.size(), before);
        QCOMPARE(rig.hal.executed.size(), size_t(2));
        QCOMPARE(rig.hal.executed[0], std::string("g91"));
        QCOMPARE(rig.hal.executed[1], std::string("m114"));
    }

    void millimetreUnitsAccepted() {
        // Files from the project's generator and from CAM tools begin with G21; inches are refused.
        Rig rig;
        QCOMPARE(rig.command("G21"), std::string("ok N0 P8 B4\n"));
        QCOMPARE(rig.command("G20"), std::string("Error:unknown command G20\nok N0 P8 B4\n"));
    }

    void lineTooLong() {
        Rig rig;
        const std::string out = rig.command("G1 X1 " + std::string(120, ' ') + "Y2");
        QCOMPARE(out, std::string("Error:line too long, Last Line: 0\nok N0 P8 B4\n"));
        QVERIFY(contains(rig.command(std::string(100, 'x').insert(0, "N1 ")), "Resend: 1"));
    }

    void garbageIsRefusedAndNothingMoves() {
        Rig rig;
        QVERIFY(rig.home());
        const int32_t a = rig.fw.position(0);
        const char* garbage[] = {"hello", "G1 X1.2.3", "G1 XY2",   "G1 X1 X2",   "M9999",     "G1 Q5",
                                 "G1 X#", "G12",       "G1 X1000", "M301 C5 P1", "M280 S999", "G1 F-5 X1"};
        for (const char* g : garbage) {
            const std::string out = rig.command(g);
            QVERIFY2(out.rfind("Error:", 0) == 0, (std::string(g) + " -> " + out).c_str());
            QVERIFY2(contains(out, "\nok N"), out.c_str());
        }
        for (int i = 0; i < 5000 && !rig.fw.motionDone(); ++i)
            rig.tickOnce();
        QVERIFY(rig.fw.motionDone());
        QVERIFY(std::abs(rig.fw.position(0) - a) <= 3);
        QCOMPARE(rig.command("hello"),
                 std::string("Error:malformed command \"hello\": no G or M command at 'H'\nok N0 P8 B4\n"));
        QCOMPARE(rig.command("M9999"), std::string("Error:unknown command M9999\nok N0 P8 B4\n"));
        QCOMPARE(rig.command("G1 Q5"), std::string("Error:G1: unexpected word Q\nok N0 P8 B4\n"));
        QVERIFY(contains(rig.command("G1 X1000"),
                         "Error:unreachable X1000.00 Y-0.51 Z341.23: link cannot reach (column A)\n"));
    }

    void positionReportSaysWhatIsKnown() {
        // Not homed: the counts are real, the Cartesian position is not known and is not made up.
        Rig rig;
        const std::string unhomed = rig.command("M114");
        QVERIFY2(unhomed.rfind("X:? Y:? Z:? Count A:3000 B:3000 C:3000\nok N0", 0) == 0,
                 unhomed.c_str()); // the rig's counts
        QVERIFY(rig.home());
        const std::string homed = rig.command("M114");
        QVERIFY2(homed.rfind("X:", 0) == 0 && homed.find('?') == std::string::npos, homed.c_str());
        // An alarm: unhomed again, and the alarm goes with every report until M999.
        rig.send("M112\n");
        rig.run(3);
        const std::string alarmed = rig.command("M114");
        QVERIFY2(alarmed.rfind("X:? Y:? Z:? Count A:", 0) == 0, alarmed.c_str());
        QVERIFY2(contains(alarmed, "\necho:alarm standing: ESTOP emergency stop (M112)\nok"), alarmed.c_str());
        QVERIFY(contains(rig.command("M999"), "echo:alarm cleared"));
        const std::string cleared = rig.command("M114");
        QVERIFY2(!contains(cleared, "alarm standing") && contains(cleared, "X:? Y:? Z:?"), cleared.c_str());
    }

    // M280 is in order with the motion: the gripper acts where the move before it ends (the
    // thesis' gripper command per point), not while the effector is on its way down.
    void gripperActsWhereTheMoveBeforeItEnds() {
        Rig rig;
        QVERIFY(rig.home());
        rig.command("G1 X0 Y0 Z250 F1200");
        rig.command("M400", 60000);
        rig.send("G1 X0 Y0 Z240 F300\nM280 P0 S90\n");
        bool moved = false;
        for (int i = 0; i < 60000 && rig.hal.servoUs == 0; ++i) {
            rig.tickOnce();
            moved = moved || rig.fw.commanded(2) < 249.0f;
            if (rig.hal.servoUs == 0)
                continue;
            // The servo's first pulse: the move has ended, the effector is at the point.
            QVERIFY(moved);
            QVERIFY2(std::fabs(rig.fw.commanded(2) - 240.0f) < 1e-3f, std::to_string(rig.fw.commanded(2)).c_str());
            QVERIFY(rig.fw.motionDone());
        }
        QCOMPARE(rig.hal.servoUs, uint16_t(544.0f + 90.0f * (2400.0f - 544.0f) / 180.0f + 0.5f));
    }

    void notHomedAndAlarmRefuseMotion() {
        Rig rig;
        QCOMPARE(rig.command("G1 X0 Y0 Z100"), std::string("Error:not homed: send G28\nok N0 P8 B4\n"));
        rig.send("M112\n");
        rig.run(3);
        QVERIFY(contains(rig.hal.tx, "Error:ALARM:ESTOP emergency stop (M112)\n//action:alarm ESTOP\n"));
        QCOMPARE(rig.command("G28"), std::string("Error:alarm ESTOP: send M999\nok N0 P8 B4\n"));
        QVERIFY(contains(rig.command("M999"), "echo:alarm cleared"));
        QVERIFY(rig.home());
    }

    // A bare M112 in CRC framing (Cap:BARE_STOPS): the emergency stop, and no framing Error or Resend.
    void bareM112InCrcFraming() {
        Rig rig;
        QVERIFY(rig.home());
        QVERIFY(contains(rig.command("M1100 S1"), "ok N0"));
        QVERIFY(contains(rig.command(crcFramed(1, "G1 X0 Y0 Z150")), "ok N1"));
        rig.run(400);
        QVERIFY(!rig.fw.motionDone());
        const size_t from = rig.hal.tx.size();
        rig.send("M112\n");
        rig.run(20);
        const std::string out = rig.hal.tx.substr(from);
        QVERIFY2(contains(out, "Error:ALARM:ESTOP emergency stop (M112)") && contains(out, "ok N1 "), out.c_str());
        QVERIFY2(!contains(out, "CRC framing required") && !contains(out, "Resend"), out.c_str());
        QVERIFY(!rig.hal.enabled);
    }

    void emergencyStopWithinOneTick() {
        Rig rig;
        QVERIFY(rig.home());
        rig.send("G1 X0 Y0 Z150\n");
        rig.run(400);
        QVERIFY(rig.hal.enabled);
        QVERIFY(!rig.fw.motionDone());
        // The bytes arrive between ticks; the very next tick has the motors off.
        rig.send("M112\n");
        rig.hal.step(0.001);
        rig.fw.controlTick();
        QVERIFY(!rig.hal.enabled);
        for (int c = 0; c < 3; ++c)
            QCOMPARE(rig.hal.dutyNow[c], int16_t(0));
        QCOMPARE(rig.fw.alarm(), delta::portable::protocol::Alarm::Estop);
        // Numbered, in the middle of a stream, lower case: also acted on at once.
        Rig rig2;
        QVERIFY(rig2.home());
        rig2.send("G1 X0 Y0 Z150\n");
        rig2.run(300);
        rig2.send(numbered(1, "m112"));
        rig2.fw.controlTick();
        QVERIFY(!rig2.hal.enabled);
    }

    void quickStopAndJogCancelFlush() {
        Rig rig;
        QVERIFY(rig.home());
        rig.command("G1 X0 Y0 Z300");
        rig.send("G1 X20 Y0 Z300\nG1 X20 Y20 Z300\n");
        rig.run(1000);
        rig.send("M410\n");
        rig.run(5);
        QVERIFY(contains(rig.hal.tx, "//action:cancel"));
        for (int i = 0; i < 5000 && !rig.fw.motionDone(); ++i)
            rig.tickOnce();
        QVERIFY(rig.fw.motionDone());
        QCOMPARE(rig.fw.alarm(), delta::portable::protocol::Alarm::None);
        const float x = rig.fw.commanded(0);
        rig.run(500);
        QCOMPARE(rig.fw.commanded(0), x); // nothing queued survived the stop
        QVERIFY(x < 20.0f);
        // Jog cancel byte stops a maintenance jog.
        const size_t from = rig.hal.tx.size();
        rig.send("M1104 C0 D20 F300\n");
        rig.run(300);
        rig.fw.onRxByte(0x85);
        QVERIFY(rig.runUntil("M1104 failed: stopped", 100, from));
        QVERIFY(rig.runUntil("ok N", 100, from));
    }

    // A G4 after long moves waits for them to end before its dwell starts: busy meanwhile, not
    // silence (a host's reply timeout would take the link for lost), and the dwell still follows.
    void dwellWaitingForMovesReportsBusy() {
        Rig rig;
        QVERIFY(rig.home());
        rig.command("G1 X0 Y0 Z300 F600"); // a long move: over 5 s at the 6 mm/s limit
        const size_t from = rig.hal.tx.size();
        rig.send("G4 P100\n");
        rig.run(4500);
        QVERIFY(!rig.fw.motionDone());
        QVERIFY(!rig.hasOk(from));
        const std::string waiting = rig.hal.tx.substr(from);
        QVERIFY2(contains(waiting, "echo:busy: processing"), waiting.c_str());
        QVERIFY(rig.runUntil("ok N", 120000, from));
        QVERIFY(rig.fw.motionDone());
    }

    void m108BreaksADwell() {
        Rig rig;
        const size_t from = rig.hal.tx.size();
        rig.send("G4 S100\n");
        rig.run(2100);
        QVERIFY(contains(rig.hal.tx.substr(from), "echo:busy: processing"));
        QVERIFY(!rig.hasOk(from));
        rig.send("M108\n");
        rig.run(5);
        QVERIFY(contains(rig.hal.tx.substr(from), "echo:wait cancelled (M108)\nok N0"));
    }

    void strongFramingBothWays() {
        Rig rig;
        QVERIFY(contains(rig.command("M1100 S1"), "ok N0 P8 B4\n"));
        QVERIFY(rig.fw.strongFraming());
        // Every reply carries ^CRC.
        std::string out = rig.command(crcFramed(1, "M114"));
        const size_t caret = out.find("^");
        QVERIFY2(caret != std::string::npos, out.c_str());
        const std::string firstLine = out.substr(0, caret);
        char hex[5];
        std::snprintf(hex, sizeof hex, "%04X", delta::portable::crc16Ccitt(firstLine.data(), firstLine.size()));
        QCOMPARE(out.substr(caret + 1, 4), std::string(hex));
        QVERIFY(contains(out, "ok N1 P8 B4^"));
        // Idempotent resend: the same line again is answered, not executed.
        rig.hal.executed.clear();
        out = rig.command(crcFramed(1, "M114"));
        QVERIFY2(out.rfind("ok N1 P8 B4^", 0) == 0, out.c_str());
        QVERIFY(rig.hal.executed.empty());
        // So is a copy of an earlier line (a host writing again the lines it has no ok for while they
        // wait in the command buffer): no Error, no Resend, nothing run.
        QVERIFY(contains(rig.command(crcFramed(2, "G90")), "ok N2 P8 B4^"));
        rig.hal.executed.clear();
        out = rig.command(crcFramed(1, "M114"));
        QVERIFY2(out.rfind("ok N2 P8 B4^", 0) == 0 && !contains(out, "Error"), out.c_str());
        QVERIFY(rig.hal.executed.empty());
        // Bad CRC and plain lines are refused with Resend.
        std::string bad = crcFramed(3, "G91");
        bad[bad.size() - 1] = bad.back() == '0' ? '1' : '0';
        QVERIFY(contains(rig.command(bad), "Resend: 3^"));
        QVERIFY(contains(rig.command("G91"), "Error:CRC framing required"));
        // The stop words bare (Cap:BARE_STOPS; the receive interrupt acted on them): taken, answered
        // with an ok for the last line taken, no Error, no Resend; the numbering goes on.
        for (const char* stop : {"M108", "M410", "m108 "}) {
            out = rig.command(stop);
            QVERIFY2(contains(out, "ok N2 P8 B4^") && !contains(out, "Error") && !contains(out, "Resend"),
                     (std::string(stop) + ": " + out).c_str());
        }
        QVERIFY(contains(rig.command("M1080"), "Error:CRC framing required")); // only the words themselves
        QVERIFY(contains(rig.command("M410 S1"), "Error:CRC framing required"));
        QVERIFY(contains(rig.command(numbered(3, "G91")), "Resend: 3^"));
        // Back to plain: the ok of M1100 S0 is still framed, then plain.
        QVERIFY(contains(rig.command(crcFramed(3, "M1100 S0")), "ok N3 P8 B4^"));
        QCOMPARE(rig.command("G90"), std::string("ok N3 P8 B4\n"));
    }

    void advancedOkCountsSlots() {
        Rig rig;
        QVERIFY(rig.home());
        // Four moves at once: the planner fills, and each ok reports the free slots.
        const size_t from = rig.hal.tx.size();
        rig.send("G1 X0 Y0 Z150 F600\nG1 X10 Y0 Z150\nG1 X10 Y10 Z150\nG1 X0 Y10 Z150\n");
        rig.run(2);
        const std::string out = rig.hal.tx.substr(from);
        QVERIFY2(contains(out, "ok N0 P7 B"), out.c_str());
        QVERIFY2(contains(out, "ok N0 P4 B4"), out.c_str());
        QVERIFY(contains(rig.command("M400", 60000), "ok"));
        QVERIFY(rig.fw.motionDone());
        QVERIFY(std::fabs(rig.fw.commanded(0) - 0.0f) < 1e-3f);
        QVERIFY(std::fabs(rig.fw.commanded(1) - 10.0f) < 1e-3f);
    }

    void reportsAndSettings() {
        Rig rig;
        QCOMPARE(rig.command("M119"),
                 std::string("Reporting endstop status\nA: open\nB: open\nC: open\nok N0 P8 B4\n"));
        rig.hal.brokenWire[1] = true;
        rig.run(3);
        QVERIFY(contains(rig.command("M119"), "B: TRIGGERED"));
        rig.hal.brokenWire[1] = false;
        QCOMPARE(rig.command("M280 P0 S90"), std::string("ok N0 P8 B4\n"));
        QCOMPARE(rig.hal.servoUs, uint16_t(1472));
        std::string out = rig.command("M503");
        QVERIFY2(contains(out, "echo:M665 C0 X0.000 Y150.000 H520.000 L230.000 K61.3497 A0.00 B420.00\n"), out.c_str());
        QVERIFY(contains(out, "echo:M665 C2 X-130.000 Y-86.000 H510.000 L230.000"));
        QVERIFY(contains(out, "echo:M665 T75.00 S10.00 Z0.00\n"));
        QVERIFY(contains(out, "echo:M1106 T"));
        QVERIFY(contains(rig.command("M301 C1 P0.5 I0.001 D0.3 F4 V0.05"), "ok"));
        QVERIFY(contains(rig.command("M301 CB"), "echo:M301 C1 P0.5000 I0.0010 D0.3000 F4.00 V0.0500\n"));
        QVERIFY(contains(rig.command("M501"), "Error:M501: no valid settings stored"));
        QVERIFY(contains(rig.command("M500"), "echo:settings stored"));
        QVERIFY(contains(rig.command("M502"), "factory settings"));
        QVERIFY(!contains(rig.command("M301 C1"), "P0.5000 I0.0010 D0.3000 F4.00"));
        QVERIFY(contains(rig.command("M501"), "echo:settings loaded"));
        QVERIFY(contains(rig.command("M301 C1"), "P0.5000 I0.0010 D0.3000 F4.00 V0.0500"));
        // Geometry: set, report, refuse nonsense.
        QVERIFY(contains(rig.command("M665 C2 H512"), "ok"));
        QVERIFY(contains(rig.command("M665"), "echo:M665 C2 X-130.000 Y-86.000 H512.000"));
        QVERIFY(contains(rig.command("M665 C2 L-1"), "Error:M665: need H > 0"));
        QVERIFY(contains(rig.command("M665 X1"), "column C0..C2"));
        QVERIFY(contains(rig.command("M1106 T200 S50 E3000"), "ok"));
        QVERIFY(contains(rig.command("M1106"), "echo:M1106 T200 S50 E3000 D160 W50\n"));
        QVERIFY(contains(rig.command("M1106 T5000 E3000"), "Error:M1106"));
        // A new board loads what was stored.
        Rig other;
        other.hal.stored = rig.hal.stored;
        Firmware fresh(other.hal);
        other.hal.tx.clear();
        fresh.begin();
        QVERIFY(contains(other.hal.tx, "echo:settings loaded"));
        QCOMPARE(fresh.settings().column[1].frictionPwm, 4.0f);
    }

    void autoReport() {
        Rig rig;
        rig.command("M154 S1");
        const size_t from = rig.hal.tx.size();
        rig.run(3100);
        const std::string out = rig.hal.tx.substr(from);
        int n = 0;
        for (size_t p = out.find("X:"); p != std::string::npos; p = out.find("X:", p + 1))
            ++n;
        QCOMPARE(n, 3);
        rig.command("M154 S0");
    }

    void watchdogAlarm() {
        Rig rig;
        QVERIFY(rig.home());
        // The main loop stops; the tick keeps running and, after 2 s, stops the motors.
        for (int i = 0; i < 2100; ++i) {
            rig.hal.step(0.001);
            rig.fw.controlTick();
        }
        QCOMPARE(rig.fw.alarm(), delta::portable::protocol::Alarm::Watchdog);
        QVERIFY(!rig.hal.enabled);
        rig.run(2);
        QVERIFY(contains(rig.hal.tx, "Error:ALARM:WATCHDOG main loop stalled\n//action:alarm WATCHDOG\n"));
    }

    void homingStallAndTimeout() {
        // A jammed runner in homing: the stall check alarms on its column within a fraction of a second.
        {
            Rig rig;
            rig.hal.jammed[0] = true;
            rig.hal.runner[0] = 5000;
            const uint32_t start = rig.fw.ticks();
            const std::string out = rig.command("G28", 130000);
            QVERIFY2(
                contains(out, "Error:ALARM:STALL no encoder motion under drive on column A\n//action:alarm STALL\n"),
                out.c_str());
            QVERIFY(contains(out, "Error:G28 failed: alarm\nok N0"));
            QVERIFY2(rig.fw.ticks() - start < 500, std::to_string(rig.fw.ticks() - start).c_str());
            QVERIFY(!rig.fw.homed());
        }
        // With the check off (M1106 D0), the homing time-out, naming the runner that did not reach its switch.
        Rig rig;
        rig.hal.jammed[0] = true;
        rig.hal.runner[0] = 5000;
        QVERIFY(contains(rig.command("M1106 D0"), "ok"));
        const std::string out = rig.command("G28", 130000);
        QVERIFY2(contains(out, "Error:ALARM:HOMING homing timed out on column A\n//action:alarm HOMING\n"),
                 out.c_str());
        QVERIFY(contains(out, "Error:G28 failed: alarm\nok N0"));
        QVERIFY(!rig.fw.homed());
    }

    void settingsOfTheLastVersionAreUpgraded() {
        // A board that stored version 1 (no stall words; its CRC where they now begin): loaded, the
        // stored values kept, the new words at their defaults. Anything else stored: factory defaults.
        Settings v1;
        defaultSettings(v1);
        v1.version = 1;
        v1.maxFollowingCounts = 2345;
        v1.column[1].kp = 7.5f;
        uint8_t* bytes = reinterpret_cast<uint8_t*>(&v1);
        const uint16_t crc = delta::portable::crc16Ccitt(bytes, offsetof(Settings, stallDuty));
        std::memcpy(bytes + offsetof(Settings, stallDuty), &crc, sizeof crc);
        Rig rig;
        rig.hal.stored.assign(bytes, bytes + kSettingsV1Bytes);
        QVERIFY(contains(rig.command("M501"), "echo:settings loaded"));
        QVERIFY(contains(rig.command("M1106"), "echo:M1106 T3 S100 E2345 D160 W50\n"));
        QVERIFY(contains(rig.command("M301 C1"), "echo:M301 C1 P7.5000"));
        Firmware fresh(rig.hal);
        rig.hal.tx.clear();
        fresh.begin();
        QVERIFY2(contains(rig.hal.tx, "echo:settings loaded"), rig.hal.tx.c_str());
        QCOMPARE(fresh.settings().maxFollowingCounts, int32_t(2345));
        QCOMPARE(fresh.settings().stallDuty, uint16_t(160));
        QVERIFY(settingsValid(fresh.settings()));
        // A corrupted version-1 record is not loaded.
        rig.hal.stored[20] ^= 0x40;
        QVERIFY(contains(rig.command("M501"), "Error:M501: no valid settings stored"));
        Firmware corrupted(rig.hal);
        rig.hal.tx.clear();
        corrupted.begin();
        QVERIFY2(contains(rig.hal.tx, "echo:settings: factory defaults"), rig.hal.tx.c_str());
        QCOMPARE(corrupted.settings().maxFollowingCounts, int32_t(1500));
    }

    void unhomedJogIntoTheSwitch() {
        Rig rig;
        rig.hal.runner[1] = 200;
        const std::string out = rig.command("M1104 C1 D-20 F240", 20000);
        QVERIFY2(contains(out, "Error:ALARM:LIMIT limit switch open (hit, or broken wire) on column B"), out.c_str());
        // Down off a pressed switch is allowed.
        QVERIFY(contains(rig.command("M999"), "alarm cleared"));
        const std::string down = rig.command("M1104 C1 D5 F240", 20000);
        QVERIFY2(!contains(down, "Error") && contains(down, "ok N0"), down.c_str());
        QVERIFY(rig.hal.runner[1] > 150);
    }

    void captureOnTheTestBoard() {
        Rig rig;
        QCOMPARE(rig.command("M1101 C0 S100 T100"), std::string("Error:not homed: send G28\nok N0 P8 B4\n"));
        QVERIFY(rig.home());
        QVERIFY(contains(rig.command("M1101 C0 S100 T1000 R1"),
                         "Error:M1101: T/R gives 1000 samples; 1..500 fit (raise R)"));
        const std::string out = rig.command("M1101 CA S200 T400 R4", 20000);
        QVERIFY2(out.rfind("CAP:BEGIN C0 N100 DT4000 S200\nCAP:0,0,", 0) == 0, out.substr(0, 120).c_str());
        // The CRC covers the sample lines.
        uint16_t crc = delta::portable::kCrc16Init;
        size_t p = out.find('\n') + 1;
        int lines = 0;
        while (out.compare(p, 8, "CAP:END ") != 0) {
            const size_t e = out.find('\n', p);
            crc = delta::portable::crc16Ccitt(out.data() + p, e - p, crc);
            p = e + 1;
            ++lines;
        }
        QCOMPARE(lines, 100);
        char hex[5];
        std::snprintf(hex, sizeof hex, "%04X", crc);
        QCOMPARE(out.substr(p, 16), std::string("CAP:END CRC") + hex + "\n");
    }

    void lookAheadKeepsSpeedThroughCollinearMoves() {
        Rig rig;
        QVERIFY(rig.home());
        rig.command("G1 X-20 Y0 Z250");
        rig.command("M400", 60000);
        rig.send("G1 X-10 Y0 Z250 F300\nG1 X0 Y0 Z250\nG1 X10 Y0 Z250\n");
        // The commanded X passes the junctions at -10 and 0 without stopping (F300 = 5 mm/s).
        float slowest = 1e9f;
        float last = rig.fw.commanded(0);
        bool started = false;
        for (int i = 0; i < 20000; ++i) {
            rig.tickOnce();
            const float x = rig.fw.commanded(0);
            const float v = (x - last) * 1000.0f;
            last = x;
            if (x > -19.0f)
                started = true;
            if (started && x > -15.0f && x < 5.0f)
                slowest = std::min(slowest, v);
            if (x >= 10.0f - 1e-4f)
                break;
        }
        QVERIFY2(slowest > 4.0f, std::to_string(slowest).c_str());
    }

    void ikDividerKeepsTheTrajectory() {
        // With IK every 8 ticks (the AVR's option) the set points equal the every-tick ones at the
        // IK samples and are interpolated between: the difference stays within a count.
        std::vector<std::array<float, 3>> reference, divided;
        for (int divider : {1, 8}) {
            Rig rig;
            QVERIFY(rig.home());
            QVERIFY(contains(rig.command("M1105 I" + std::to_string(divider)), "ok"));
            QVERIFY(contains(rig.command("M1105"), ("I" + std::to_string(divider) + "\n").c_str()));
            rig.command("G1 X-20 Y10 Z250 F300");
            rig.command("G1 X20 Y-10 Z230");
            auto& log = divider == 1 ? reference : divided;
            for (int i = 0; i < 60000 && !(rig.fw.motionDone() && i > 100); ++i) {
                rig.tickOnce();
                log.push_back({rig.fw.setpoint(0), rig.fw.setpoint(1), rig.fw.setpoint(2)});
            }
            QVERIFY(rig.fw.motionDone());
            QVERIFY(std::fabs(rig.fw.commanded(0) - 20.0f) < 1e-3f);
        }
        QVERIFY(reference.size() > 1000);
        float worst = 0;
        for (size_t i = 0; i < std::min(reference.size(), divided.size()); ++i)
            for (int c = 0; c < 3; ++c)
                worst = std::max(worst, std::fabs(reference[i][c] - divided[i][c]));
        qInfo("largest set-point difference, IK every tick vs every 8 ticks: %.3f counts", worst);
        QVERIFY(worst <= 1.0f);
        QVERIFY(contains(Rig().command("M1105 I0"), "Error:M1105: I (IK divider) must be 1..16"));
    }

    void motorsOffRefusesMotionAndNothingWedges() {
        // M18 then G1: the tick plays no move while the motors are off, so the move is refused
        // (not queued to wait forever, nor to run at the next M17); M400 returns at once.
        Rig rig;
        QVERIFY(rig.home());
        QVERIFY(contains(rig.command("G1 X0 Y0 Z150"), "ok N0"));
        QVERIFY(contains(rig.command("M400", 60000), "ok N0"));
        QCOMPARE(rig.command("M18"), std::string("ok N0 P8 B4\n"));
        QVERIFY(!rig.hal.enabled);
        const float z = rig.fw.commanded(2);
        const int32_t a = rig.fw.position(0);
        rig.hal.executed.clear();
        QCOMPARE(rig.command("G1 X10 Y0 Z150"), std::string("Error:motors off: send M17\nok N0 P8 B4\n"));
        QCOMPARE(rig.command("M1101 C0 S100 T100"), std::string("Error:motors off: send M17\nok N0 P8 B4\n"));
        QCOMPARE(rig.command("M303 C0"), std::string("Error:motors off: send M17\nok N0 P8 B4\n"));
        QCOMPARE(rig.command("M400", 50), std::string("ok N0 P8 B4\n"));
        QCOMPARE(rig.hal.executed, std::vector<std::string>{"M400"});
        // M17: motors on where they are; nothing stale runs.
        QCOMPARE(rig.command("M17"), std::string("ok N0 P8 B4\n"));
        rig.run(2000);
        QVERIFY2(std::fabs(rig.fw.commanded(0)) < 0.5f, std::to_string(rig.fw.commanded(0)).c_str()); // not 10
        QVERIFY(std::fabs(rig.fw.commanded(2) - z) < 0.5f);
        QVERIFY(std::abs(rig.fw.position(0) - a) <= 3);
        QVERIFY(contains(rig.command("G1 X10 Y0 Z150"), "ok N0"));
        QVERIFY(contains(rig.command("M400", 60000), "ok N0"));
        QVERIFY(std::fabs(rig.fw.commanded(0) - 10.0f) < 1e-3f);
    }

    void executedLineHook() {
        Rig rig;
        rig.hal.executed.clear();
        rig.command(numbered(1, "M114"));
        rig.command(numbered(2, "G4 P5"));
        rig.command(numbered(3, "bad"));
        QCOMPARE(rig.hal.executed.size(), size_t(2));
        QCOMPARE(rig.hal.executed[0], std::string("M114"));
        QCOMPARE(rig.hal.executed[1], std::string("G4 P5"));
    }

    void jobLineCountCountsWhatRanUntilM110() {
        // M1108 S1 T<tag> counts every line that runs after it (refused ones not), M1108 S0 and
        // M110 stop it (neither counted); the count and tag stay for a host to read after.
        Rig rig;
        QVERIFY(contains(rig.command("M1108"), "echo:M1108 T0 J0 S0\nok"));
        QVERIFY(contains(rig.command("M1108 S1 T4711"), "ok"));
        rig.command("M114");
        rig.command("G4 P5");
        QVERIFY(contains(rig.command("G1 X0 Y0 Z100"), "Error:not homed")); // refused: not counted
        rig.command("M280 P0 S10");
        QVERIFY(contains(rig.command("M1108"), "echo:M1108 T4711 J3 S1\n")); // a report while counting counts
        rig.command("M110 N0");
        rig.command("M114");
        QVERIFY(contains(rig.command("M1108"), "echo:M1108 T4711 J4 S0\n"));
        QVERIFY(contains(rig.command("M1108 S1 T0"), "Error:M1108: S0 or S1 T1..65535"));
        QVERIFY(contains(rig.command("M1108 S1 T9"), "ok"));
        rig.command("M114");
        rig.command("M1108 S0");
        rig.command("M114");
        QVERIFY(contains(rig.command("M1108"), "echo:M1108 T9 J1 S0\n"));
    }

    void jobLineCountRestartedWhileCountingStartsAtZero() {
        // An M1108 S1 while a count runs starts the new count at 0, as one after M1108 S0 does:
        // it is not a line of the new count (nor of the old one).
        Rig rig;
        QVERIFY(contains(rig.command("M1108 S1 T5"), "ok"));
        rig.command("M114");
        QVERIFY(contains(rig.command("M1108 S1 T6"), "ok"));
        QVERIFY(contains(rig.command("M1108"), "echo:M1108 T6 J0 S1\n"));
        rig.command("M114");
        QVERIFY(contains(rig.command("M1108"), "echo:M1108 T6 J2 S1\n")); // the M114 and the report before it
    }
};

QTEST_GUILESS_MAIN(TstProtocol)
#include "tst_protocol.moc"
