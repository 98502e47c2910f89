// Single-producer single-consumer byte ring shared between an interrupt and the main loop.
#pragma once

#include <stdint.h>

namespace delta {
namespace fw {

// Capacity N - 1 bytes. One side pushes, the other pops; each index is written by one side only,
// and 16-bit indices are read atomically because the AVR side reads them with interrupts off
// where it matters (the reader owns tail_, the writer owns head_).
template <uint16_t N> class ByteRing {
public:
    bool push(uint8_t byte) {
        const uint16_t next = static_cast<uint16_t>((head_ + 1) % N);
        if (next == tail_)
            return false;
        data_[head_] = byte;
        head_ = next;
        return true;
    }
    bool pop(uint8_t& byte) {
        if (tail_ == head_)
            return false;
        byte = data_[tail_];
        tail_ = static_cast<uint16_t>((tail_ + 1) % N);
        return true;
    }
    // Oldest byte without removing it.
    bool peek(uint8_t& byte) const {
        if (tail_ == head_)
            return false;
        byte = data_[tail_];
        return true;
    }
    uint16_t used() const { return static_cast<uint16_t>((head_ + N - tail_) % N); }
    uint16_t free() const { return static_cast<uint16_t>(N - 1 - used()); }
    void clear() { tail_ = head_; }

private:
    volatile uint16_t head_ = 0;
    volatile uint16_t tail_ = 0;
    uint8_t data_[N];
};

} // namespace fw
} // namespace delta
