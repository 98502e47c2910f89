// Stall detection: a runner that does not move while its motor is driven hard (jam, motor off, dead encoder).
//
// A healthy runner under a duty of at least `stallDuty` (M1106 D) breaks away and moves a count
// within a few tens of milliseconds (docs/protocol.md, "Stall check": the plant's friction, motor
// and inertia give the numbers). So when a column's |duty| stays at or above D, its error outside
// the motion tolerance T (a runner within T is where it should be, whatever its PID's integral
// holds), and its encoder shows no count for `stallMs` (M1106 W), the runner is jammed, its motor
// is not driving it (once it has coasted to a stop), or its encoder does not see it move: the
// control tick raises the STALL alarm on that column. Only while its set point moves, though: a
// runner held at a set point that stands still (the pen pressed on the bed, a runner against its
// hard stop) is expected not to move, however hard its PID pushes; the limit E stays for that.
// With the effector on the bed (the pen drawing at the lowest Z) the bed holds it, and a runner
// whose drop would push it lower waits for the others through the links: up to 71 ms with the
// thesis friction in the drawing job (tests/firmware/tst_plant_faults). There the stall time is
// kBedContactFactor times W. The following-error limit E cannot see these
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
    static constexpr uint8_t kBedContactFactor = 4;
    static constexpr float kBedContactMm = 0.5f;  // commanded Z this close to the bed: in contact

    // stallDuty 0 turns the check off; windowTicks: the stall time in control ticks.
    void configure(uint16_t stallDuty, uint32_t windowTicks);
    // From rest (motors enabled, a mode entered): no column has been driven yet.
    void reset();
    // Every control tick: bit c set when column c's count changed at this tick.
    void moved(uint8_t mask) { moved_ = static_cast<uint8_t>(moved_ | mask); }
    // Every control tick after the PID, with the duties it wrote, the PIDs (their errors), the
    // tolerance in 1/16 count and the set points (any fixed-point scale): the stalled column, or -1.
    // cartesian: a Cartesian motion mode; zMm, bedZMm: its commanded Z and the bed's (M665 Z), read
    // only at a check (a float compare every tick costs the AVR ~200 cycles).
    int8_t tick(const int16_t duty[3], const Pid pid[3], int32_t toleranceQ4, const int32_t setpoint[3], bool cartesian,
                const float& zMm, const float& bedZMm) {
        if (--countdown_ != 0)
            return -1;
        return check(duty, pid, toleranceQ4, setpoint, cartesian && zMm <= bedZMm + kBedContactMm);
    }
    uint16_t stallDuty() const { return duty_; }

private:
    DELTA_FW_SAFETY_NOINLINE int8_t check(const int16_t duty[3], const Pid pid[3], int32_t toleranceQ4,
                                          const int32_t setpoint[3], bool onBed);

    uint8_t countdown_ = kCheckTicks;
    uint8_t moved_ = 0;
    uint8_t limit_ = 0;            // checks in a row driven without a count → stalled
    uint16_t bedLimit_ = 0;        // the same with the effector on the bed
    uint16_t driven_[3] = {0, 0, 0};  // checks in a row each column was driven without a count
    int32_t lastSetpoint_[3] = {0, 0, 0};  // the set points at the last check
    int16_t duty_ = 0;             // |duty| at or above this drives the runner (0: off)
};

} } // namespace delta::fw
