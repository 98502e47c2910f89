// Line composition, CRC framing and non-blocking hand-off of replies to the HAL.
#include "firmware/core/output.h"

#include "core/portable/crc16.h"
#include "firmware/core/text.h"
#include "firmware/hal/hal.h"

namespace delta {
namespace fw {

Output& Output::begin() {
    length_ = 0;
    line_[0] = 0;
    return *this;
}

Output& Output::chr(char c) {
    if (length_ < kLineMax)
        line_[length_++] = c;
    line_[length_] = 0;
    return *this;
}

Output& Output::str(const char* s) {
    while (*s)
        chr(*s++);
    return *this;
}

Output& Output::str(const FlashText* s) {
    for (unsigned i = 0;; ++i) {
        const char c = flashChar(s, i);
        if (c == 0)
            return *this;
        chr(c);
    }
}

Output& Output::escapedByte(uint8_t b) {
    if (b >= 0x20 && b < 0x7F && b != '\\')
        return chr(static_cast<char>(b));
    char buf[4];
    formatHex16(buf, b);
    return chr('\\').chr('x').chr(buf[2]).chr(buf[3]);
}

Output& Output::escaped(const char* s) {
    while (*s)
        escapedByte(static_cast<uint8_t>(*s++));
    return *this;
}

Output& Output::num(int32_t v) {
    char buf[12];
    const size_t n = formatInteger(buf, v);
    for (size_t i = 0; i < n; ++i)
        chr(buf[i]);
    return *this;
}

Output& Output::fixed(float v, uint8_t decimals) {
    char buf[20];
    const size_t n = formatFixed(buf, v, decimals);
    for (size_t i = 0; i < n; ++i)
        chr(buf[i]);
    return *this;
}

Output& Output::hex(uint16_t v) {
    char buf[4];
    formatHex16(buf, v);
    for (int i = 0; i < 4; ++i)
        chr(buf[i]);
    return *this;
}

void Output::end() {
    const uint16_t need = static_cast<uint16_t>(length_ + 1 + (crc_ ? 5 : 0));
    if (ring_.free() < need) {
        ++dropped_;
        return;
    }
    for (uint8_t i = 0; i < length_; ++i)
        ring_.push(static_cast<uint8_t>(line_[i]));
    if (crc_) {
        char buf[4];
        formatHex16(buf, portable::crc16Ccitt(line_, length_));
        ring_.push(static_cast<uint8_t>(portable::protocol::kCrcMark));
        for (int i = 0; i < 4; ++i)
            ring_.push(static_cast<uint8_t>(buf[i]));
    }
    ring_.push('\n');
    length_ = 0;
}

void Output::flush(Hal& hal) {
    while (true) {
        if (pendingOffset_ == pendingLength_) {
            pendingOffset_ = pendingLength_ = 0;
            size_t room = hal.serialTxFree();
            if (room > sizeof pending_)
                room = sizeof pending_;
            while (pendingLength_ < room && ring_.pop(pending_[pendingLength_]))
                ++pendingLength_;
            if (pendingLength_ == 0)
                return;
        }
        const size_t taken =
            hal.serialWrite(pending_ + pendingOffset_, static_cast<size_t>(pendingLength_ - pendingOffset_));
        if (taken == 0)
            return;
        pendingOffset_ = static_cast<uint8_t>(pendingOffset_ + taken);
    }
}

} // namespace fw
} // namespace delta
