// Wire protocol constants shared by the firmware and the host's line protocol client (docs/protocol.md).
//
// Header-only, C++14 (Debian's avr-gcc 5.4), no library beyond <stdint.h>.
#pragma once

#include <stdint.h>

namespace delta {
namespace portable {
namespace protocol {

constexpr int kVersion = 1;              // PROTOCOL_VERSION in M115 and the banner
constexpr int kMaxLineBytes = 96;        // longest line, framing included, without '\n'
constexpr char kChecksumMark = '*';      // plain Marlin framing: N<n> <cmd>*<xor decimal>
constexpr char kCrcMark = '^';           // strong framing: N<n> <cmd>^<CRC-16 as 4 upper-case hex>
constexpr uint8_t kJogCancelByte = 0x85; // single-byte jog cancel (never in text G-code)
// Feed hold (Cap:FEED_HOLD): out-of-band bytes like the jog cancel, acted on in the receive
// interrupt and never part of a line. Above 0x7F, so no ASCII G-code (nor a comment the host
// strips) contains them; '!' and '~' (Grbl's) can occur in comments and messages.
constexpr uint8_t kFeedHoldByte = 0x81; // decelerate along the path at M1105 A and hold there
constexpr uint8_t kResumeByte = 0x82;   // go on along the same path
// The stop words M112, M410 and M108 bare (no N, no checksum) are taken in CRC framing as well
// (Cap:BARE_STOPS): the receive interrupt acted on them; the line gets an ok for the last line
// taken, no Error and no Resend. Without the capability CRC framing refuses them (Error, Resend).
// M115's capabilities in the order the firmware prints them (Cap:<name>:1, then
// Cap:RX_BUFFER:<bytes>): one text, each name ended by a 0, so the firmware keeps it in flash as
// it is and the host looks the names up in the same list. Capability numbers are its indices.
#define DELTA_PROTOCOL_CAP_NAMES                                                                                       \
    "ADVANCED_OK\0EMERGENCY_PARSER\0AUTOREPORT_POS\0JOG_CANCEL_BYTE\0DELTA_CRC16\0STEP_CAPTURE\0AUTOTUNE\0"            \
    "HALT_ON_REFUSAL\0AUTOTUNE_SAMPLES\0JOB_LINE_COUNT\0FEED_HOLD\0EXEC_REPORT\0BARE_STOPS\0TRACE"
enum class Cap : uint8_t {
    AdvancedOk,
    EmergencyParser,
    AutoreportPos,
    JogCancelByte,
    Crc16,
    StepCapture,
    Autotune,
    HaltOnRefusal,
    AutotuneSamples,
    JobLineCount,
    FeedHold,
    ExecReport,
    BareStops,
    Trace,
    Count
};
constexpr const char* kRxBufferCap = "RX_BUFFER";
// Cap:TRACE_MAX_HZ:<hz> (after RX_BUFFER): the highest M1109 S this board takes (1..kTraceMaxHz).
#define DELTA_PROTOCOL_TRACE_MAX_HZ_CAP "TRACE_MAX_HZ"
constexpr const char* kTraceMaxHzCap = DELTA_PROTOCOL_TRACE_MAX_HZ_CAP;
// The index of capability `name` (len bytes) in DELTA_PROTOCOL_CAP_NAMES, or Cap::Count.
inline Cap capByName(const char* name, unsigned len) {
    const char* names = DELTA_PROTOCOL_CAP_NAMES;
    const char* end = names + sizeof DELTA_PROTOCOL_CAP_NAMES;
    for (uint8_t i = 0; names < end; ++i) {
        unsigned n = 0;
        while (names[n] != 0)
            ++n;
        if (n == len) {
            unsigned k = 0;
            while (k < n && names[k] == name[k])
                ++k;
            if (k == n)
                return static_cast<Cap>(i);
        }
        names += n + 1;
    }
    return Cap::Count;
}
constexpr uint32_t kBusyIntervalMs = 2000; // "echo:busy: processing" period during blocking commands
// The longest a G28 may take: the firmware's own bound from the travel and the homing speeds
// (firmware/core/settings.h, homingBoundMs; then the HOMING alarm "homing timed out", the column
// named) is never longer; what a host waits for a homing at most (plus its margin).
constexpr uint32_t kHomingLimitMs = 120000;
// An M303 relay autotune that has not oscillated its cycles after this long fails ("no
// oscillation within 60 s"); what a host waits for one at most (plus its margin).
constexpr uint32_t kAutotuneLimitMs = 60000;

// Reply prefixes (firmware → host).
constexpr const char* kOk = "ok";
constexpr const char* kResend = "Resend: ";
constexpr const char* kError = "Error:";
constexpr const char* kEcho = "echo:";
constexpr const char* kAction = "//action:";
constexpr const char* kBusy = "echo:busy: processing";
constexpr const char* kStart = "start";
constexpr const char* kCapturePrefix = "CAP:";
// The custom M-codes (docs/protocol.md, Commands), by name. Each number once; its command word
// as text (DELTA_PROTOCOL_M_JOG is "M1104") is made from it, for the lines a host writes and the
// texts that name the command (the firmware keeps those literals as they were).
#define DELTA_PROTOCOL_TEXT_(x) #x
#define DELTA_PROTOCOL_TEXT(x) DELTA_PROTOCOL_TEXT_(x)
#define DELTA_PROTOCOL_MCODE_STRONG_FRAMING 1100  // S1: CRC framing both ways after its ok, S0: plain
#define DELTA_PROTOCOL_MCODE_STEP_CAPTURE 1101    // C S<counts> T<ms> R<decimation>: a step response
#define DELTA_PROTOCOL_MCODE_JOG 1104             // C D<mm> F<mm/min>: one runner (before homing too)
#define DELTA_PROTOCOL_MCODE_MOTION_LIMITS 1105   // V A J R H L I: speeds, acceleration, IK divider
#define DELTA_PROTOCOL_MCODE_POSITION_LIMITS 1106 // T S E D W: tolerance, settle, following, stall
#define DELTA_PROTOCOL_MCODE_HALT_ON_REFUSAL 1107 // S1: skip the lines after a refused one, S0: off
#define DELTA_PROTOCOL_MCODE_JOB_LINE_COUNT 1108  // S1 T<tag>: count the lines run, S0: stop, bare: report
#define DELTA_PROTOCOL_MCODE_TRACE 1109           // S<hz>: trace the counts at hz samples a second, S0: stop
#define DELTA_PROTOCOL_M_STRONG_FRAMING "M" DELTA_PROTOCOL_TEXT(DELTA_PROTOCOL_MCODE_STRONG_FRAMING)
#define DELTA_PROTOCOL_M_STEP_CAPTURE "M" DELTA_PROTOCOL_TEXT(DELTA_PROTOCOL_MCODE_STEP_CAPTURE)
#define DELTA_PROTOCOL_M_JOG "M" DELTA_PROTOCOL_TEXT(DELTA_PROTOCOL_MCODE_JOG)
#define DELTA_PROTOCOL_M_MOTION_LIMITS "M" DELTA_PROTOCOL_TEXT(DELTA_PROTOCOL_MCODE_MOTION_LIMITS)
#define DELTA_PROTOCOL_M_POSITION_LIMITS "M" DELTA_PROTOCOL_TEXT(DELTA_PROTOCOL_MCODE_POSITION_LIMITS)
#define DELTA_PROTOCOL_M_HALT_ON_REFUSAL "M" DELTA_PROTOCOL_TEXT(DELTA_PROTOCOL_MCODE_HALT_ON_REFUSAL)
#define DELTA_PROTOCOL_M_JOB_LINE_COUNT "M" DELTA_PROTOCOL_TEXT(DELTA_PROTOCOL_MCODE_JOB_LINE_COUNT)
#define DELTA_PROTOCOL_M_TRACE "M" DELTA_PROTOCOL_TEXT(DELTA_PROTOCOL_MCODE_TRACE)
namespace mcode {
constexpr int32_t kStrongFraming = DELTA_PROTOCOL_MCODE_STRONG_FRAMING;
constexpr int32_t kStepCapture = DELTA_PROTOCOL_MCODE_STEP_CAPTURE;
constexpr int32_t kJog = DELTA_PROTOCOL_MCODE_JOG;
constexpr int32_t kMotionLimits = DELTA_PROTOCOL_MCODE_MOTION_LIMITS;
constexpr int32_t kPositionLimits = DELTA_PROTOCOL_MCODE_POSITION_LIMITS;
constexpr int32_t kHaltOnRefusal = DELTA_PROTOCOL_MCODE_HALT_ON_REFUSAL;
constexpr int32_t kJobLineCount = DELTA_PROTOCOL_MCODE_JOB_LINE_COUNT;
constexpr int32_t kTrace = DELTA_PROTOCOL_MCODE_TRACE;
} // namespace mcode
// M1108's report: "echo:M1108 T<tag> J<lines executed since M1108 S1> S<1 counting|0 stopped>".
constexpr const char* kJobCountReport = "echo:" DELTA_PROTOCOL_M_JOB_LINE_COUNT " T";
// The Cartesian part of a position report (M114, M154) while the robot is not homed: unknown,
// never a made-up 0; the counts that follow are real.
// (Also as macros, for a board that keeps these literals in flash.)
#define DELTA_PROTOCOL_POSITION_UNKNOWN "X:? Y:? Z:?"
constexpr const char* kPositionUnknown = DELTA_PROTOCOL_POSITION_UNKNOWN;
// After every position report while an alarm stands: "echo:alarm standing: <code> <text>[ on column <c>]".
#define DELTA_PROTOCOL_ALARM_STANDING "echo:alarm standing: "
constexpr const char* kAlarmStanding = DELTA_PROTOCOL_ALARM_STANDING;
// The feed hold's reports: the hold has brought the robot to rest; the resume byte was taken.
#define DELTA_PROTOCOL_HELD "echo:hold"
#define DELTA_PROTOCOL_RESUMED "echo:resumed"
constexpr const char* kHeld = DELTA_PROTOCOL_HELD;
constexpr const char* kResumed = DELTA_PROTOCOL_RESUMED;

// The executing-line report (Cap:EXEC_REPORT), sent while a job line count runs (M1108 S1):
//   "echo:exec T<tag> J<n> P<per mille>[ <event>]"
// J: the job line (M1108's count, 1 = the first line after M1108 S1) the robot is executing: the
// planner's head move, or the command that waits (a dwell, M400); P: how much of it is done, in
// thousandths (of a move's length; 0 for a wait); P1000: line n and every line before it have
// finished and nothing runs. J0: nothing of the job has run yet. Sent at most every
// kExecReportMs, and only when J or P changed; at once, with an event word, when a feed hold is at
// rest, a resume is taken, a quick stop (M410, the jog cancel byte) or an alarm (M112 among them)
// stops the robot: then J and P say where it stopped (lines taken after J never ran), and every
// report says so until the next count starts (M1108 S1).
#define DELTA_PROTOCOL_EXEC_REPORT "echo:exec T"
constexpr const char* kExecReport = DELTA_PROTOCOL_EXEC_REPORT;
constexpr uint32_t kExecReportMs = 100;
constexpr int kExecDone = 1000; // P of a finished line
#define DELTA_PROTOCOL_EXEC_HELD "held"
#define DELTA_PROTOCOL_EXEC_RESUMED "resumed"
#define DELTA_PROTOCOL_EXEC_STOPPED "stopped"
#define DELTA_PROTOCOL_EXEC_ALARM "alarm"
constexpr const char* kExecHeld = DELTA_PROTOCOL_EXEC_HELD;
constexpr const char* kExecResumed = DELTA_PROTOCOL_EXEC_RESUMED;
constexpr const char* kExecStopped = DELTA_PROTOCOL_EXEC_STOPPED;
constexpr const char* kExecAlarm = DELTA_PROTOCOL_EXEC_ALARM;

// The trace (Cap:TRACE, docs/protocol.md "Trace"): M1109 S<hz> (1..kTraceMaxHz; a board may take
// fewer, its refusal says how many) samples the measured counts on the control tick every
// P = tracePeriodMs(hz) ms and answers "echo:M1109 P<P>" before its ok (P0 for M1109 S0, which stops).
// Sample k, taken k·P ms after that M1109 ran, is the line
//   "TR<ss> <A> <B> <C> <dA> <dB> <dC>"
// ss: k mod 256 as two upper-case hex digits (00 first); A B C: the measured counts; dX: column
// X's set point (rounded to a count) minus its count. A sample the transmit buffer has no room for
// is dropped (its number is skipped): a gap in ss is a lost sample.
#define DELTA_PROTOCOL_TRACE_PREFIX "TR"
#define DELTA_PROTOCOL_TRACE_PERIOD "echo:" DELTA_PROTOCOL_M_TRACE " P"
constexpr const char* kTracePrefix = DELTA_PROTOCOL_TRACE_PREFIX;
constexpr const char* kTracePeriodReply = DELTA_PROTOCOL_TRACE_PERIOD;
constexpr int kTraceMaxHz = 200;
// The sample period [ms] of M1109 S<hz>: 1000 / hz rounded to the nearest ms (hz 1..kTraceMaxHz).
constexpr int tracePeriodMs(int hz) {
    return (2000 + hz) / (2 * hz);
}

// Alarm codes, as in "Error:ALARM:<code> <text>" and "//action:alarm <code>".
enum class Alarm : uint8_t { None = 0, Limit, Following, Homing, Estop, Watchdog, Stall };

inline const char* alarmCode(Alarm a) {
    switch (a) {
    case Alarm::None:
        return "NONE";
    case Alarm::Limit:
        return "LIMIT";
    case Alarm::Following:
        return "FOLLOWING";
    case Alarm::Homing:
        return "HOMING";
    case Alarm::Estop:
        return "ESTOP";
    case Alarm::Watchdog:
        return "WATCHDOG";
    case Alarm::Stall:
        return "STALL";
    }
    return "NONE";
}

} // namespace protocol
} // namespace portable
} // namespace delta
