// Firmware → host line writer: composes one line, frames it (CRC-16 in strong mode), queues it for the HAL.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "core/portable/protocol.h"
#include "firmware/core/flash_text.h"
#include "firmware/core/ring_buffer.h"

namespace delta {
namespace fw {

class Hal;

#ifndef DELTA_FW_TX_BUFFER
#define DELTA_FW_TX_BUFFER 512
#endif

class Output {
public:
    static constexpr uint16_t kSize = DELTA_FW_TX_BUFFER;
    static constexpr uint8_t kLineMax = 160; // longest composed line, framing excluded

    // Line composition (main loop). end() queues the line with its framing and '\n'; a line that
    // does not fit is dropped whole (callers check free() first) and counted in dropped().
    Output& begin();
    Output& str(const char* s);
    Output& str(const FlashText* s); // a DELTA_FW_FLASH text
    // Host text echoed back: printable ASCII as it is, any other byte (and '\\') as \xHH, so that
    // an error line never carries a byte a host would drop the line for.
    Output& escaped(const char* s);
    Output& escapedByte(uint8_t b);
    Output& chr(char c);
    Output& num(int32_t v);
    Output& fixed(float v, uint8_t decimals);
    Output& hex(uint16_t v);
    void end();

    // Text composed so far in the current line (for CRCs over reports).
    const char* text() const { return line_; }
    uint8_t length() const { return length_; }

    void setCrc(bool on) { crc_ = on; }
    bool crc() const { return crc_; }
    uint16_t free() const { return ring_.free(); }
    bool empty() const { return ring_.used() == 0 && pendingOffset_ == pendingLength_; }
    // Bytes composed that the board has not taken yet (the ring's and those handed over in part).
    uint16_t waiting() const { return static_cast<uint16_t>(ring_.used() + (pendingLength_ - pendingOffset_)); }
    uint32_t dropped() const { return dropped_; }

    // Hands queued bytes to the board, as many as its transmit buffer takes.
    void flush(Hal& hal);

private:
    ByteRing<kSize> ring_;
    char line_[kLineMax + 1];
    uint8_t length_ = 0;
    bool crc_ = false;
    uint32_t dropped_ = 0;
    uint8_t pending_[32]; // taken from the ring, not yet accepted by the board
    uint8_t pendingOffset_ = 0, pendingLength_ = 0;
};

} // namespace fw
} // namespace delta
