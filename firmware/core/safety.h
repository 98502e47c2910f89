// Stall detection: a runner that does not move while its motor is driven hard (jam, motor off, dead encoder).
//
// A healthy runner under a duty of at least `stallDuty` (M1106 D) breaks away and moves a count
// within a few tens of milliseconds (docs/protocol.md, "Stall check": the plant's friction, motor
// and inertia give the numbers). Every kCheckTicks control ticks (a look), for each column whose
// set point moved since the last look and whose |duty| is at or above D:
// - no count: its error outside the motion tolerance T (a runner within T is where it should be,
//   whatever its PID's integral holds) and its encoder without a count for `stallMs` (M1106 W) of
//   looks: jammed, or its encoder does not see it move;
// - falling behind: its error along the drive grew by kBehindQ4 over the last W of looks (at most
//   kHistory − 1), in looks in a row in which it never shrank by more than kSlackQ4, the runner
//   never moved faster than in the row's first look and the drive kept its direction, it is outside T,
//   and the runner now moves kSlowerCounts a look slower than in the row's first look (a weak loop
//   that lags at a steady speed, the thesis' P 0.5, is not a fault): a runner coasting with
//   its motor off (its encoder counting, slowing down whatever the duty; a healthy runner that
//   lags under a hard drive speeds up).
// Either raises the STALL alarm on that column. Only while its set point moves: a runner held at a
// set point that stands still (the pen pressed on the bed, a runner against its hard stop) is
// expected not to move, however hard its PID pushes; the limit E stays for that.
// With the effector on the bed (the pen drawing at the lowest Z) the bed holds it, and a runner
// whose drop would push it lower waits for the others through the links: up to 71 ms with the
// thesis friction in the drawing job (tests/firmware/tst_plant_faults). There the no-count time is
// kBedContactFactor times W, and falling behind is not looked at. The following-error limit E
// cannot see these soon enough (it must allow a capture step and the homing lead).
//
// Cost: the tick records which counts changed (a bit a column, in the loop that reads them) and
// calls tick(), a decrement; the looks run every kCheckTicks ticks (integers only; on the Mega
// every 16: at 8 the falling-behind look put the moving tick's mean over its 4 000-cycle target).
#pragma once

#include <stdint.h>

#include "firmware/core/inlining.h"
#include "firmware/core/pid.h"

namespace delta {
namespace fw {

class StallGuard {
public:
    static constexpr uint8_t kCheckTicks = 16; // a look every this many control ticks
    static constexpr uint8_t kBedContactFactor = 4;
    static constexpr float kBedContactMm = 0.5f; // commanded Z this close to the bed: in contact
    static constexpr int16_t kBehindQ4 = 3 * 16; // growth of the error over W (1/16 count) that is falling behind
    static constexpr uint8_t kHistory = 8;       // looks of error history kept (a power of 2)
    static constexpr int16_t kSlackQ4 = 16;      // a dip this small (a count landing) does not end a row
    static constexpr int16_t kSlowerCounts = 2;  // counts a look the runner must have slowed by since the row's first

    // stallDuty 0 turns the check off; windowTicks: the stall time in control ticks.
    void configure(uint16_t stallDuty, uint32_t windowTicks);
    // From rest (motors enabled, a mode entered): no column has been driven yet.
    void reset();
    // Every control tick: bit c set when column c's count changed at this tick.
    void moved(uint8_t mask) { moved_ = static_cast<uint8_t>(moved_ | mask); }
    // Every control tick after the PID, with the duties it wrote, the PIDs (their errors), the
    // tolerance in 1/16 count, the set points (any fixed-point scale) and the counts: the stalled column, or -1.
    // cartesian: a Cartesian motion mode; zMm, bedZMm: its commanded Z and the bed's (M665 Z), read
    // only at a check (a float compare every tick costs the AVR ~200 cycles).
    int8_t tick(const int16_t duty[3], const Pid pid[3], int32_t toleranceQ4, const int32_t setpoint[3],
                const int32_t position[3], bool cartesian, const float& zMm, const float& bedZMm) {
        if (--countdown_ != 0)
            return -1;
        return check(duty, pid, toleranceQ4, setpoint, position, cartesian && zMm <= bedZMm + kBedContactMm);
    }
    uint16_t stallDuty() const { return duty_; }

private:
    DELTA_FW_NOINLINE int8_t check(const int16_t duty[3], const Pid pid[3], int32_t toleranceQ4,
                                   const int32_t setpoint[3], const int32_t position[3], bool onBed);

    uint8_t countdown_ = kCheckTicks;
    uint8_t moved_ = 0;
    uint8_t limit_ = 0;                    // checks in a row driven without a count → stalled
    uint16_t bedLimit_ = 0;                // the same with the effector on the bed
    uint16_t driven_[3] = {0, 0, 0};       // checks in a row each column was driven without a count
    uint8_t behindChecks_ = 0;             // checks over which falling behind is measured: W's, at most kHistory − 1
    uint8_t slot_ = 0;                     // history_'s entry of the last check
    uint8_t behindUp_ = 0;                 // bit c: column c's row is driven with a positive duty
    uint8_t behind_[3] = {0, 0, 0};        // checks in a row each column fell behind (its error did not shrink)
    int16_t lastAlong_[3] = {0, 0, 0};     // its error along its drive at the last check (1/16 count)
    int16_t behindSpeed_[3] = {0, 0, 0};   // counts along the drive in the first check of the row
    int16_t history_[3][kHistory] = {};    // the error along the drive at the last kHistory checks
    uint16_t lastPosition_[3] = {0, 0, 0}; // the counts at the last check (low 16 bits)
    int32_t lastSetpoint_[3] = {0, 0, 0};  // the set points at the last check
    int16_t duty_ = 0;                     // |duty| at or above this drives the runner (0: off)
};

} // namespace fw
} // namespace delta
