// The receive side of the wire below the framing: the receive ring the RX interrupt fills (store)
// and the line assembly the main loop reads it with (read), each received line once, in order,
// with what went wrong with it (too long, a control byte, lost for want of room).
//
// The ring carries the host's bytes as they came, but for two escapes (kEscape and a byte): a
// control byte inside a line (kEscape itself among them) as kEscape, byte; and where the ring
// overflowed, kEscape, '\n' (never escaped: it ends a line), then the number of lines lost there
// (4 bytes, least significant first). A lost line gets its answer in order (Got::Lost): the
// mark waits for room in the ring, or the main loop takes it once the ring is empty.
#pragma once

#include <stdint.h>

#include "core/portable/protocol.h"
#include "firmware/core/line_framer.h"
#include "firmware/core/ring_buffer.h"
#include "firmware/hal/hal.h"

namespace delta {
namespace fw {

// The ring's size per board (a power of two; the Mega sets a smaller one in its CMakeLists.txt).
// It is what lets a host keep lines in flight beyond the command buffer: M115 reports its usable
// size as Cap:RX_BUFFER (docs/protocol.md, Window).
#ifndef DELTA_FW_RX_BUFFER
#define DELTA_FW_RX_BUFFER 1024
#endif

class LineInput {
public:
    static constexpr uint16_t kRingBytes = DELTA_FW_RX_BUFFER - 1; // usable bytes of the receive ring
    enum class Got : uint8_t { Nothing, Lost, Line };

    // RX interrupt: a byte of a line (the emergency bytes are taken before).
    void store(uint8_t byte);
    // Line ends stored in the ring (a flush mark counts these).
    uint32_t storedLines() const { return stored_; }

    // Main loop: reads the ring into text (kMaxLineBytes + 1 bytes, the same buffer until the line
    // ends): Line once a line ended (length(), fault(), badByte(), index() describe it until
    // lineDone()), Lost for each line the interrupt could not store, Nothing when the ring is empty.
    Got read(Hal& hal, char* text);
    uint8_t length() const { return length_; }
    LineFault fault() const { return fault_; }
    uint8_t badByte() const { return badByte_; }      // the first control byte of the line (LineFault::ControlByte)
    uint32_t index() const { return assembled_ - 1; } // which received line it was (for flushes)
    void lineDone() {
        length_ = 0;
        fault_ = LineFault::None;
    }

private:
    static constexpr uint8_t kEscape = 0x01;
    void markLost();             // RX interrupt: the mark of lost lines, when the ring has room
    bool takeLostMark(Hal& hal); // main loop: the mark straight from the interrupt's state

    ByteRing<DELTA_FW_RX_BUFFER> ring_;
    // receive interrupt: the ring had no room in the current line (the rest of it is dropped), the
    // current line has a non-blank byte; lost lines wait for their mark, lines lost since the last mark
    bool dropping_ = false, text_ = false;
    volatile bool markPending_ = false;
    volatile uint32_t lost_ = 0;
    volatile uint32_t stored_ = 0; // line ends stored in the ring
    // main loop: the line in assembly
    uint8_t length_ = 0;
    LineFault fault_ = LineFault::None;
    uint8_t badByte_ = 0;
    uint32_t lostToAnswer_ = 0; // lines the receive interrupt could not store, still to answer
    uint32_t assembled_ = 0;    // line ends read from the ring (the interrupt counts the same in stored_)
};

} // namespace fw
} // namespace delta
