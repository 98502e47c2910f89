// The trace (Cap:TRACE, M1109; docs/protocol.md "Trace"): the measured counts and each runner's set point minus its
// count, sampled on the control tick at a fixed period, written as "TR" lines by the main loop.
//
// The tick never waits for the wire: it copies a sample into a small ring (due(), take()), and the
// main loop writes what the ring holds (send()) only where few bytes wait for the wire ahead of the
// line and the output keeps the room the command answers need after it; a sample without room, in
// the ring or on the wire, is dropped and its number skipped, so the host sees the gap. C++14, no heap.
#pragma once

#include <stdint.h>

#include "core/portable/protocol.h"

// The highest rate a board traces at (M1109 S; the Mega sets its own in its CMakeLists.txt).
#ifndef DELTA_FW_TRACE_MAX_HZ
#define DELTA_FW_TRACE_MAX_HZ 200
#endif
// Samples the tick may hold for the main loop (a power of two).
#ifndef DELTA_FW_TRACE_SLOTS
#define DELTA_FW_TRACE_SLOTS 4
#endif

namespace delta {
namespace fw {

class Hal;
class Output;

class Trace {
public:
    static constexpr uint16_t kMaxHz = DELTA_FW_TRACE_MAX_HZ;
    static constexpr uint8_t kSlots = DELTA_FW_TRACE_SLOTS;
    static_assert(kMaxHz >= 1 && kMaxHz <= portable::protocol::kTraceMaxHz, "a board traces at 1..kTraceMaxHz");
    static_assert(kSlots > 0 && (kSlots & (kSlots - 1)) == 0, "the trace ring is a power of two");
    // The room a trace line leaves in the output for the command answers (receive() and execute()
    // compose theirs only with this much free).
    static constexpr uint16_t kReplyRoom = 200;
    // A trace line goes out only while at most this many bytes wait for the wire ahead of it (the
    // output's and the board's transmit buffer's): an answer composed after it then waits behind
    // two lines at most (~100 bytes, 9 ms at 115 200 Bd), and on a full link the trace yields.
    static constexpr uint16_t kBacklogBytes = 64;

    // Main loop, with the tick held off (Critical): sampling every periodTicks ticks from the next
    // tick on (sample 0), or off (0). The ring is emptied and the numbering starts at 0.
    void start(uint16_t periodTicks);
    bool on() const { return period_ != 0; }

    // Control tick: true at the tick of a sample (k·period ticks after the first). (Inline: the
    // Mega's tick pays a load and a compare for it while no trace runs.)
#if defined(__GNUC__)
    __attribute__((always_inline))
#endif
    inline bool
    due() {
        if (countdown_ == 0 || --countdown_ != 0)
            return false;
        countdown_ = period_;
        return true;
    }
    // Control tick, at a due tick: the sample into the ring (dropped when the ring is full).
    // count: the measured counts; setpointQ: the set points in 1/4096 count.
#if defined(__GNUC__)
    __attribute__((noinline)) // only at a sample's tick: out of the tick's every-tick path
#endif
    void
    take(const int32_t count[3], const int32_t setpointQ[3]);

    // Main loop: the samples taken since, as TR lines, each one only where at most kBacklogBytes
    // wait for the wire and it leaves kReplyRoom bytes free in the output; the others dropped.
    void send(Output& out, Hal& hal);

private:
    struct Sample {
        uint8_t seq;
        int32_t count[3];
        int32_t setpointQ[3];
    };
    uint16_t period_ = 0, countdown_ = 0; // the main loop sets them in a critical section (start)
    uint8_t seq_ = 0;                     // the tick's: the next sample's number
    Sample ring_[kSlots];
    uint8_t head_ = 0;           // the main loop's
    volatile uint8_t count_ = 0; // samples in the ring: the tick adds, the main loop takes
    // The board's transmit buffer: its size, as the most Hal::serialTxFree() has said (it is empty
    // at the start and whenever the link is idle), so that size minus free is what waits in it.
    uint16_t txCapacity_ = 0;
};

} // namespace fw
} // namespace delta
