// Wire protocol constants shared by the firmware and the host's line protocol client (docs/protocol.md).
//
// Header-only, C++14 (Debian's avr-gcc 5.4), no library beyond <stdint.h>.
#pragma once

#include <stdint.h>

namespace delta { namespace portable { namespace protocol {

constexpr int kVersion = 1;                 // PROTOCOL_VERSION in M115 and the banner
constexpr int kMaxLineBytes = 96;           // longest line, framing included, without '\n'
constexpr char kChecksumMark = '*';         // plain Marlin framing: N<n> <cmd>*<xor decimal>
constexpr char kCrcMark = '^';              // strong framing: N<n> <cmd>^<CRC-16 as 4 upper-case hex>
constexpr uint8_t kJogCancelByte = 0x85;    // single-byte jog cancel (never in text G-code)
// Feed hold (Cap:FEED_HOLD): out-of-band bytes like the jog cancel, acted on in the receive
// interrupt and never part of a line. Above 0x7F, so no ASCII G-code (nor a comment the host
// strips) contains them; '!' and '~' (Grbl's) can occur in comments and messages.
constexpr uint8_t kFeedHoldByte = 0x81;     // decelerate along the path at M1105 A and hold there
constexpr uint8_t kResumeByte = 0x82;       // go on along the same path
constexpr const char* kFeedHoldCap = "FEED_HOLD";
constexpr uint32_t kBusyIntervalMs = 2000;  // "echo:busy: processing" period during blocking commands

// Reply prefixes (firmware → host).
constexpr const char* kOk = "ok";
constexpr const char* kResend = "Resend: ";
constexpr const char* kError = "Error:";
constexpr const char* kEcho = "echo:";
constexpr const char* kAction = "//action:";
constexpr const char* kBusy = "echo:busy: processing";
constexpr const char* kStart = "start";
constexpr const char* kCapturePrefix = "CAP:";
// M1108's report: "echo:M1108 T<tag> J<lines executed since M1108 S1> S<1 counting|0 stopped>".
constexpr int kJobCountCode = 1108;
constexpr const char* kJobCountReport = "echo:M1108 T";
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

// Alarm codes, as in "Error:ALARM:<code> <text>" and "//action:alarm <code>".
enum class Alarm : uint8_t { None = 0, Limit, Following, Homing, Estop, Watchdog, Stall };

inline const char* alarmCode(Alarm a) {
    switch (a) {
    case Alarm::None: return "NONE";
    case Alarm::Limit: return "LIMIT";
    case Alarm::Following: return "FOLLOWING";
    case Alarm::Homing: return "HOMING";
    case Alarm::Estop: return "ESTOP";
    case Alarm::Watchdog: return "WATCHDOG";
    case Alarm::Stall: return "STALL";
    }
    return "NONE";
}

} } } // namespace delta::portable::protocol
