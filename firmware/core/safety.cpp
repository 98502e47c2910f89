// Stall detection (safety.h): a column driven at or above the stall duty without a count for the stall time.
#include "firmware/core/safety.h"

namespace delta { namespace fw {

void StallGuard::configure(uint16_t stallDuty, uint32_t windowTicks) {
    duty_ = static_cast<int16_t>(stallDuty > 0x7FFF ? 0x7FFF : stallDuty);
    // Whole checks, rounded up (a window shorter than a check is one check); at most 255 (2 s at 1 kHz).
    const uint32_t checks = (windowTicks + kCheckTicks - 1) / kCheckTicks;
    limit_ = static_cast<uint8_t>(checks < 1 ? 1 : checks > 255 ? 255 : checks);
    bedLimit_ = static_cast<uint16_t>(limit_ * kBedContactFactor);
    reset();
}

void StallGuard::reset() {
    countdown_ = kCheckTicks;
    moved_ = 0;
    driven_[0] = driven_[1] = driven_[2] = 0;
}

int8_t StallGuard::check(const int16_t duty[3], const Pid pid[3], int32_t toleranceQ4, const int32_t setpoint[3],
                         bool onBed) {
    countdown_ = kCheckTicks;
    uint8_t moved = moved_;
    moved_ = 0;
    if (duty_ == 0)
        return -1;
    for (uint8_t c = 0; c < 3; ++c, moved = static_cast<uint8_t>(moved >> 1)) {
        const int16_t d = duty[c];
        const int32_t e = pid[c].lastErrorQ4();
        const bool commanded = setpoint[c] != lastSetpoint_[c];
        lastSetpoint_[c] = setpoint[c];
        // A count since the last check, a set point that stood still (nothing is expected to move),
        // a duty a stuck runner may see, or the runner within the tolerance (the relay of M303
        // leaves its column's error as it was): not driven.
        if ((moved & 1) != 0 || !commanded || (d < duty_ && d > -duty_) || (e <= toleranceQ4 && e >= -toleranceQ4)) {
            driven_[c] = 0;
            continue;
        }
        // Driven with no count since the last check (the last count before it): for as many checks in a row.
        if (driven_[c] < 0xFFFF)
            ++driven_[c];
        if (driven_[c] >= (onBed ? bedLimit_ : limit_))
            return static_cast<int8_t>(c);
    }
    return -1;
}

} } // namespace delta::fw
