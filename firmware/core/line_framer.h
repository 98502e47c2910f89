// Host → firmware line framing: Marlin line numbers and XOR checksums, the CRC-16 strong framing, comments.
#pragma once

#include <stddef.h>
#include <stdint.h>

namespace delta { namespace fw {

enum class FrameStatus : uint8_t {
    Empty,      // nothing to do (blank or comment-only line): no reply
    Accepted,   // command points at the command text
    Duplicate,  // strong framing: the last accepted line again; answer ok, do not execute
    Refused,    // error names the reason; resend says whether to ask for last + 1
};

struct Frame {
    FrameStatus status = FrameStatus::Empty;
    const char* error = nullptr;  // "checksum mismatch", ...
    bool resend = false;
    char* command = nullptr;      // inside the caller's buffer, terminated, trimmed
};

class LineFramer {
public:
    // Frames one received line (without its terminator; the buffer is modified). overflow: the
    // line was longer than the limit and was cut.
    Frame process(char* line, size_t length, bool overflow);

    int32_t lastLine() const { return last_; }
    void setStrong(bool strong) { strong_ = strong; }
    bool strong() const { return strong_; }

private:
    int32_t last_ = 0;
    bool strong_ = false;
};

// Watches the raw receive stream (in the RX interrupt) for M112, M410, M108 at the start of a
// line (after an optional N<n>) and for the jog-cancel byte.
class EmergencyParser {
public:
    enum class Event : uint8_t { None, Estop, QuickStop, Break, JogCancel };
    Event feed(uint8_t byte);

private:
    enum class State : uint8_t { LineStart, LineNumber, AfterNumber, M, Code, Ignore };
    State state_ = State::LineStart;
    uint16_t code_ = 0;
};

} } // namespace delta::fw
