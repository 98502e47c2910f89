// Host → firmware line framing: Marlin line numbers and XOR checksums, the CRC-16 strong framing, comments.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "firmware/core/flash_text.h"

namespace delta {
namespace fw {

enum class FrameStatus : uint8_t {
    Empty,     // nothing to do (blank or comment-only line): no reply
    Accepted,  // command points at the command text
    Duplicate, // strong framing: the last accepted line again; answer ok, do not execute
    Refused,   // error names the reason; resend says whether to ask for last + 1
};

// What the line assembly saw go wrong with a line before its framing was looked at.
enum class LineFault : uint8_t {
    None,
    TooLong,     // more than kMaxLineBytes: the rest was dropped
    ControlByte, // a control byte (NUL, 0x01..0x1F but tab, 0x7F) inside the line
    Lost,        // the receive ring was full: the line (or its end) was never stored
};

struct Frame {
    FrameStatus status = FrameStatus::Empty;
    const FlashText* error = nullptr; // "checksum mismatch", ...
    bool resend = false;
    char* command = nullptr; // inside the caller's buffer, terminated, trimmed
};

class LineFramer {
public:
    // Frames one received line (without its terminator; the buffer is modified). A line with a
    // fault is refused whole (Resend when it began with N<digits> or the host numbers its lines).
    Frame process(char* line, size_t length, LineFault fault);

    int32_t lastLine() const { return last_; }
    // Strong framing on or off; off (M1100 S0) also ends numbering (a plain sender may follow).
    void setStrong(bool strong) {
        strong_ = strong;
        if (!strong)
            numbering_ = false;
    }
    bool strong() const { return strong_; }
    // The host numbers its lines: a numbered line was accepted since the reset, the last bare
    // M110 or M1100 S0. Bare lines other than M110, M112, M410 and M108 are then refused.
    bool numbering() const { return numbering_; }

private:
    Frame numberedLine(char* p, char* mark); // N<n> <command><mark><checksum>, the framing checked
    Frame bareLine(char* command);
    int32_t last_ = 0;
    bool strong_ = false;
    bool numbering_ = false;
};

// Watches the raw receive stream (in the RX interrupt) for M112, M410, M108 at the start of a
// line (after an optional N<n>) and for the single bytes: jog cancel, feed hold and resume.
class EmergencyParser {
public:
    enum class Event : uint8_t { None, Estop, QuickStop, Break, JogCancel, FeedHold, Resume };
    Event feed(uint8_t byte);

private:
    enum class State : uint8_t { LineStart, LineNumber, AfterNumber, M, Code, Ignore };
    State state_ = State::LineStart;
    uint16_t code_ = 0;
};

} // namespace fw
} // namespace delta
