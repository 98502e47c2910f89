// Marlin and CRC-16 line framing of received lines, and the receive-interrupt emergency parser.
#include "firmware/core/line_framer.h"

#include "core/portable/crc16.h"
#include "core/portable/protocol.h"
#include "firmware/core/text.h"

namespace delta {
namespace fw {

namespace {
bool isSpace(char c) {
    return c == ' ' || c == '\t';
}
bool isDigit(char c) {
    return c >= '0' && c <= '9';
}
char upper(char c) {
    return (c >= 'a' && c <= 'z') ? static_cast<char>(c - 'a' + 'A') : c;
}

int hexValue(char c) {
    if (c >= '0' && c <= '9')
        return c - '0';
    c = upper(c);
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

// The number of an M command at p ("M110 N0" → 110), −1 when p holds none (or a longer number).
int32_t mCode(const char* p) {
    if (upper(p[0]) != 'M' || !isDigit(p[1]))
        return -1;
    int32_t code = 0;
    for (int i = 1; i < 6; ++i) {
        if (!isDigit(p[i]))
            return code;
        code = code * 10 + (p[i] - '0');
    }
    return -1;
}

bool isM110(const char* p) {
    return mCode(p) == 110;
}

// The N word of an M110 command, if any.
bool m110Number(const char* p, int32_t& n) {
    p += 4;
    while (*p) {
        if (upper(*p) == 'N') {
            const char* q = p + 1;
            return parseInteger(q, n);
        }
        ++p;
    }
    return false;
}

Frame refuse(const FlashText* why, bool resend) {
    Frame f;
    f.status = FrameStatus::Refused;
    f.error = why;
    f.resend = resend;
    return f;
}

// A ';' comment runs to the end of the line (as in Marlin, a checksum after it is not seen):
// cut off, with the blanks before it; the length of what is left.
size_t cutComment(char* p) {
    for (char* c = p; *c; ++c) {
        if (*c == ';') {
            *c = 0;
            break;
        }
    }
    size_t n = 0;
    while (p[n])
        ++n;
    while (n > 0 && isSpace(p[n - 1]))
        p[--n] = 0;
    return n;
}

// The checksum mark (the last '*' or '^') of the n bytes at p, or nullptr.
char* findMark(char* p, size_t n) {
    for (size_t i = n; i > 0; --i) {
        if (p[i - 1] == portable::protocol::kChecksumMark || p[i - 1] == portable::protocol::kCrcMark)
            return p + i - 1;
    }
    return nullptr;
}

// Whether the checksum after `mark` (CRC-16 after '^', the XOR after '*') is that of p up to it.
bool checksumOk(const char* p, const char* mark) {
    const size_t framed = static_cast<size_t>(mark - p);
    const char* s = mark + 1;
    if (*mark == portable::protocol::kCrcMark) {
        uint16_t crc = 0;
        int digits = 0;
        for (; digits < 4; ++digits) {
            const int v = hexValue(s[digits]);
            if (v < 0)
                break;
            crc = static_cast<uint16_t>((crc << 4) | static_cast<uint16_t>(v));
        }
        return digits == 4 && s[4] == 0 && crc == portable::crc16Ccitt(p, framed);
    }
    int32_t sum = -1;
    return parseInteger(s, sum) && *s == 0 && sum == portable::xorChecksum(p, framed);
}

// The command from its first byte, blanks around it cut off.
char* trimmed(char* command) {
    while (isSpace(*command))
        ++command;
    size_t c = 0;
    while (command[c])
        ++c;
    while (c > 0 && isSpace(command[c - 1]))
        command[--c] = 0;
    return command;
}

Frame accepted(char* command) {
    Frame f;
    f.status = FrameStatus::Accepted;
    f.command = command;
    return f;
}
} // namespace

Frame LineFramer::process(char* line, size_t length, LineFault fault) {
    line[length] = 0;
    char* p = line;
    while (isSpace(*p))
        ++p;
    const bool numbered = upper(*p) == 'N' && (isDigit(p[1]) || p[1] == '-');
    const bool resend = numbered || numbering_ || strong_; // a lost line has no text to look at
    switch (fault) {
    case LineFault::None:
        break;
    case LineFault::TooLong:
        return refuse(DELTA_FW_FLASH("line too long"), resend);
    case LineFault::ControlByte:
        return refuse(DELTA_FW_FLASH("control byte in line"), resend);
    case LineFault::Lost:
        return refuse(DELTA_FW_FLASH("receive buffer overflow: line lost"), resend);
    }
    const size_t n = cutComment(p);
    if (n == 0)
        return Frame();
    char* mark = findMark(p, n);
    // The stop words bare (M112, M410, M108; Cap:BARE_STOPS), as the receive interrupt's emergency
    // parser acted on them already: taken in every framing, without N or CRC, answered with an ok
    // for the last line taken (no Error, no Resend); anything else bare is refused in CRC framing.
    const int32_t bare = numbered || mark ? -1 : mCode(p);
    const bool stopWord = (bare == 112 || bare == 410 || bare == 108) && p[4] == 0;
    if (strong_ && !stopWord && (!numbered || !mark || *mark != portable::protocol::kCrcMark))
        return refuse(DELTA_FW_FLASH("CRC framing required (N<n> <command>^<crc>)"), true);
    if (numbered && !mark)
        return refuse(DELTA_FW_FLASH("No Checksum with line number"), true);
    if (!numbered && mark)
        return refuse(DELTA_FW_FLASH("No Line Number with checksum"), true);
    return numbered ? numberedLine(p, mark) : bareLine(p);
}

Frame LineFramer::numberedLine(char* p, char* mark) {
    if (!checksumOk(p, mark))
        return refuse(DELTA_FW_FLASH("checksum mismatch"), true);
    *mark = 0;
    const char* q = p + 1;
    int32_t number = 0;
    if (!parseInteger(q, number))
        return refuse(DELTA_FW_FLASH("bad line number"), true);
    char* command = trimmed(p + (q - p));
    const bool m110 = isM110(command);
    // In CRC framing every number up to the last accepted one was taken (numbers run without a
    // gap since M110, each line checked): a copy of any of them, such as the unconfirmed lines a
    // host writes again while the firmware still works on them, is answered and not run.
    if (strong_ && number <= last_ && !m110) {
        Frame f;
        f.status = FrameStatus::Duplicate;
        return f;
    }
    if (number != last_ + 1 && !m110)
        return refuse(DELTA_FW_FLASH("Line Number is not Last Line Number+1"), true);
    int32_t set = number;
    if (m110)
        m110Number(command, set);
    last_ = set;
    numbering_ = true;
    return accepted(command);
}

Frame LineFramer::bareLine(char* command) {
    // A host that numbers its lines sends nothing bare but the stops (which the receive
    // interrupt acted on already) and a bare M110 (starting over, plain): anything else bare is
    // a damaged numbered line (e.g. the tail after a '\n' flipped into it) and must not run.
    const int32_t code = mCode(command);
    if (code == 110) {
        int32_t set = 0;
        if (m110Number(command, set))
            last_ = set;
        numbering_ = false;
    } else if (numbering_ && code != 112 && code != 410 && code != 108) {
        return refuse(DELTA_FW_FLASH("line number required (this host numbers its lines)"), true);
    }
    return accepted(command);
}

EmergencyParser::Event EmergencyParser::feed(uint8_t byte) {
    if (byte == portable::protocol::kJogCancelByte)
        return Event::JogCancel;
    if (byte == portable::protocol::kFeedHoldByte)
        return Event::FeedHold;
    if (byte == portable::protocol::kResumeByte)
        return Event::Resume;
    const char c = static_cast<char>(byte);
    const bool end = c == '\n' || c == '\r';
    Event event = Event::None;
    switch (state_) {
    case State::LineStart:
        if (isSpace(c) || end)
            break;
        if (upper(c) == 'N')
            state_ = State::LineNumber;
        else if (upper(c) == 'M')
            state_ = State::M;
        else
            state_ = State::Ignore;
        break;
    case State::LineNumber:
        if (isDigit(c) || c == '-')
            break;
        if (isSpace(c))
            state_ = State::AfterNumber;
        else if (upper(c) == 'M')
            state_ = State::M;
        else
            state_ = State::Ignore;
        break;
    case State::AfterNumber:
        if (isSpace(c))
            break;
        state_ = upper(c) == 'M' ? State::M : State::Ignore;
        break;
    case State::M:
        if (isDigit(c)) {
            code_ = static_cast<uint16_t>(c - '0');
            state_ = State::Code;
        } else {
            state_ = State::Ignore;
        }
        break;
    case State::Code:
        if (isDigit(c)) {
            code_ = static_cast<uint16_t>(code_ * 10u + static_cast<uint16_t>(c - '0'));
            if (code_ > 999)
                state_ = State::Ignore;
            break;
        }
        if (end || isSpace(c) || c == '*' || c == '^' || c == ';') {
            if (code_ == 112)
                event = Event::Estop;
            else if (code_ == 410)
                event = Event::QuickStop;
            else if (code_ == 108)
                event = Event::Break;
        }
        state_ = State::Ignore;
        break;
    case State::Ignore:
        break;
    }
    if (end)
        state_ = State::LineStart;
    return event;
}

} // namespace fw
} // namespace delta
