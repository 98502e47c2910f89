// The receive ring and the line assembly: see line_input.h.
#include "firmware/core/line_input.h"

#include "firmware/core/critical.h"

namespace delta {
namespace fw {

void LineInput::store(uint8_t byte) {
    const bool end = byte == '\n' || byte == '\r';
    if (markPending_)
        markLost(); // lines were lost before this one: their mark goes first
    if (!dropping_ && !markPending_) {
        if (end) {
            if (ring_.push(byte)) {
                stored_ = stored_ + 1; // counted once stored: a flush mark counts stored lines only
                text_ = false;
                return;
            }
        } else if ((byte < 0x20 && byte != '\t') || byte == 0x7F) { // a control byte (kEscape among them)
            if (ring_.free() >= 2) {
                ring_.push(kEscape);
                ring_.push(byte);
                text_ = true;
                return;
            }
        } else if (ring_.push(byte)) {
            if (byte != ' ' && byte != '\t')
                text_ = true;
            return;
        }
    }
    // No room (or the mark of earlier lost lines still waits for room): this line is lost, from
    // this byte to its end.
    dropping_ = true;
    if (!end) {
        if (byte != ' ' && byte != '\t')
            text_ = true;
        return;
    }
    if (text_ && lost_ != 0xFFFFFFFFu)
        lost_ = lost_ + 1; // a blank line lost needs no answer (it would get none)
    text_ = false;
    dropping_ = false;
    markPending_ = true;
    markLost();
}

void LineInput::markLost() {
    if (ring_.free() < 6)
        return;
    ring_.push(kEscape);
    ring_.push('\n');
    for (uint8_t i = 0; i < 4; ++i)
        ring_.push(static_cast<uint8_t>(lost_ >> (8 * i)));
    lost_ = 0;
    markPending_ = false;
}

// The mark of lost lines that the receive interrupt could not write for want of room, taken
// straight from it once the ring is empty (it would have been the next byte): the lost lines are
// answered without waiting for the host to send more. True when there is more to read.
bool LineInput::takeLostMark(Hal& hal) {
    Critical cs(hal);
    if (ring_.used() != 0)
        return true; // bytes arrived meanwhile: they come first
    if (!markPending_)
        return false;
    lostToAnswer_ = lost_;
    lost_ = 0;
    markPending_ = false;
    length_ = 0; // the first lost line's stored head
    fault_ = LineFault::None;
    return true;
}

LineInput::Got LineInput::read(Hal& hal, char* text) {
    for (;;) {
        if (lostToAnswer_ > 0) { // lines the receive interrupt could not store: refused, in order
            --lostToAnswer_;
            return Got::Lost;
        }
        uint8_t b;
        if (!ring_.pop(b)) {
            if (!markPending_ || !takeLostMark(hal))
                return Got::Nothing;
            continue;
        }
        if (b == kEscape) {
            uint8_t v = 0;
            ring_.pop(v); // written with its escape in one interrupt: present
            if (v == '\n') {
                // The ring overflowed: the line in assembly is the first lost one, and its end
                // is not in the ring (nor counted in stored_).
                uint32_t lost = 0;
                for (uint8_t i = 0; i < 4; ++i) {
                    uint8_t x = 0;
                    ring_.pop(x);
                    lost |= static_cast<uint32_t>(x) << (8 * i);
                }
                lostToAnswer_ = lost;
                length_ = 0;
                fault_ = LineFault::None;
            } else if (fault_ == LineFault::None) {
                fault_ = LineFault::ControlByte;
                badByte_ = v;
            }
            continue;
        }
        if (b != '\n' && b != '\r') {
            if (length_ < portable::protocol::kMaxLineBytes)
                text[length_++] = static_cast<char>(b);
            else if (fault_ == LineFault::None)
                fault_ = LineFault::TooLong;
            continue;
        }
        ++assembled_;
        return Got::Line;
    }
}

} // namespace fw
} // namespace delta
