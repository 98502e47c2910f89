// Stall detection: a runner that does not move while its motor is driven hard (jam, motor off, dead encoder).
//
// A healthy runner under a duty of at least `stallDuty` (M1106 D) breaks away and moves a count
// within a few tens of milliseconds (docs/protocol.md, "Stall check": the plant's friction, motor
// and inertia give the numbers). So when a column's |duty| stays at or above D, its error outside
// the motion tolerance T (a runner within T is where it should be, whatever its PID's integral
// holds), and its encoder shows no count for `stallMs` (M1106 W), the runner is jammed, its motor
// is not driving it (once it has coasted to a stop), or its encoder does not see it move: the
// control tick raises the STALL alarm on that column. The following-error limit E cannot see these
// soon enough (it must allow a capture step and the homing lead).
//
// Cost: the tick records which counts changed (a bit a column, in the loop that reads them) and
// calls tick(), a decrement; the duties and errors are looked at every kCheckTicks ticks (integers only).
#pragma once

#include <stdint.h>

#include "firmware/core/pid.h"

namespace delta { namespace fw {

#if defined(__GNUC__)
#define DELTA_FW_SAFETY_NOINLINE __attribute__((noinline))
#else
#define DELTA_FW_SAFETY_NOINLINE
#endif

class StallGuard {
public:
    static constexpr uint8_t kCheckTicks = 8;  // the duties are checked every this many control ticks

    // stallDuty 0 turns the check off; windowTicks: the stall time in control ticks.
    void configure(uint16_t stallDuty, uint32_t windowTicks);
    // From rest (motors enabled, a mode entered): no column has been driven yet.
    void reset();
    // Every control tick: bit c set when column c's count changed at this tick.
    void moved(uint8_t mask) { moved_ = static_cast<uint8_t>(moved_ | mask); }
    // Every control tick after the PID, with the duties it wrote, the PIDs (their errors) and the
    // tolerance in 1/16 count: the stalled column, or -1.
    int8_t tick(const int16_t duty[3], const Pid pid[3], int32_t toleranceQ4) {
        if (--countdown_ != 0)
            return -1;
        return check(duty, pid, toleranceQ4);
    }
    uint16_t stallDuty() const { return duty_; }

private:
    DELTA_FW_SAFETY_NOINLINE int8_t check(const int16_t duty[3], const Pid pid[3], int32_t toleranceQ4);

    uint8_t countdown_ = kCheckTicks;
    uint8_t moved_ = 0;
    uint8_t limit_ = 0;            // checks in a row driven without a count → stalled
    uint8_t driven_[3] = {0, 0, 0};  // checks in a row each column was driven without a count
    int16_t duty_ = 0;             // |duty| at or above this drives the runner (0: off)
};

} } // namespace delta::fw
