// The control tick's set-point units: 1/4096 count (Q12, Pid::kSetpointOne), conversions to them
// and the ramp of one set point toward a target (homing, jog).
#pragma once

#include <stdint.h>
#include <string.h>

#include "firmware/core/pid.h"

namespace delta {
namespace fw {

// A value already in the tick's set-point units (1/4096 count) to an integer, rounded.
// (The sign from the float's sign bit: a soft-float compare is a library call on the AVR; -0 gives
// 0 either way.)
inline int32_t toQRaw(float q) {
    uint32_t bits;
    memcpy(&bits, &q, sizeof bits);
    return static_cast<int32_t>((bits >> 31) != 0 ? q - 0.5f : q + 0.5f);
}
// Counts (float) to the tick's set-point units, rounded.
inline int32_t toQ(float counts) {
    return toQRaw(counts * static_cast<float>(Pid::kSetpointOne));
}
inline int32_t countsToQ(int32_t counts) {
    return counts * Pid::kSetpointOne;
}

// One tick of a ramp: the set point spQ moves by stepQ toward targetQ (velQ: its step, the PID's
// feed-forward), landing on it exactly; true once there (velQ then 0).
#if defined(__GNUC__)
__attribute__((noinline)) // one copy for the homing's and the jog's ramps
#endif
inline bool
rampToward(int32_t& spQ, int32_t& velQ, int32_t targetQ, int32_t stepQ) {
    const int32_t d = targetQ - spQ;
    if (d <= stepQ && d >= -stepQ) {
        spQ = targetQ;
        velQ = 0;
        return true;
    }
    velQ = d > 0 ? stepQ : -stepQ;
    spQ += velQ;
    return false;
}

} // namespace fw
} // namespace delta
