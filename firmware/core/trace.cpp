// The trace's samples: taken on the control tick, written as "TR<ss> <A> <B> <C> <dA> <dB> <dC>" by the main loop.
#include "firmware/core/trace.h"

#include "firmware/core/critical.h"
#include "firmware/core/output.h"
#include "firmware/core/pid.h"
#include "firmware/hal/hal.h"

namespace delta {
namespace fw {

namespace {
char hexDigit(uint8_t v) {
    return static_cast<char>(v < 10 ? '0' + v : 'A' + (v - 10));
}
} // namespace

void Trace::start(uint16_t periodTicks) {
    period_ = periodTicks;
    countdown_ = periodTicks != 0 ? 1 : 0; // sample 0 at the next tick
    seq_ = 0;
    head_ = 0;
    count_ = 0;
}

void Trace::take(const int32_t count[3], const int32_t setpointQ[3]) {
    const uint8_t seq = seq_;
    seq_ = static_cast<uint8_t>(seq + 1);
    const uint8_t n = count_;
    if (n >= kSlots)
        return; // the main loop has not taken the samples before: this one is lost
    Sample& s = ring_[(head_ + n) & (kSlots - 1)];
    s.seq = seq;
    for (uint8_t i = 0; i < 3; ++i) {
        s.count[i] = count[i];
        s.setpointQ[i] = setpointQ[i];
    }
    count_ = static_cast<uint8_t>(n + 1);
}

void Trace::send(Output& out, Hal& hal) {
    while (count_ != 0) {
        // The tick writes only behind the samples in the ring: the one at head_ stays as it is.
        const Sample& s = ring_[head_];
        out.begin()
            .str(portable::protocol::kTracePrefix)
            .chr(hexDigit(static_cast<uint8_t>(s.seq >> 4)))
            .chr(hexDigit(static_cast<uint8_t>(s.seq & 15)));
        for (uint8_t i = 0; i < 3; ++i)
            out.chr(' ').num(s.count[i]);
        for (uint8_t i = 0; i < 3; ++i) // the set point rounded to a count, as the settle checks
            out.chr(' ').num(((s.setpointQ[i] + Pid::kSetpointOne / 2) >> 12) - s.count[i]);
        {
            Critical cs(hal);
            head_ = static_cast<uint8_t>((head_ + 1) & (kSlots - 1));
            count_ = static_cast<uint8_t>(count_ - 1);
        }
        // Few bytes ahead of it on their way to the wire, and the line with its framing and '\n' and
        // the answers' room after it in the output; else it is dropped.
        const size_t txFree = hal.serialTxFree();
        if (txFree > txCapacity_)
            txCapacity_ = static_cast<uint16_t>(txFree < 0xFFFF ? txFree : 0xFFFF);
        const uint32_t waiting = out.waiting() + (txCapacity_ - (txFree < txCapacity_ ? txFree : txCapacity_));
        const uint16_t need = static_cast<uint16_t>(out.length() + 1 + (out.crc() ? 5 : 0) + kReplyRoom);
        if (waiting <= kBacklogBytes && out.free() >= need)
            out.end();
    }
}

} // namespace fw
} // namespace delta
