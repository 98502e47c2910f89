// Stall detection (safety.h): a column driven hard without a count, or falling behind, for the stall time.
#include "firmware/core/safety.h"

namespace delta {
namespace fw {

void StallGuard::configure(uint16_t stallDuty, uint32_t windowTicks) {
    duty_ = static_cast<int16_t>(stallDuty > 0x7FFF ? 0x7FFF : stallDuty);
    // Whole checks, rounded up (a window shorter than a check is one check); at most 255 (2 s at 1 kHz).
    const uint32_t checks = (windowTicks + kCheckTicks - 1) / kCheckTicks;
    limit_ = static_cast<uint8_t>(checks < 1 ? 1 : checks > 255 ? 255 : checks);
    bedLimit_ = static_cast<uint16_t>(limit_ * kBedContactFactor);
    behindChecks_ = static_cast<uint8_t>(limit_ < kHistory - 1 ? limit_ : kHistory - 1);
    reset();
}

void StallGuard::reset() {
    countdown_ = kCheckTicks;
    moved_ = 0;
    driven_[0] = driven_[1] = driven_[2] = 0;
    behind_[0] = behind_[1] = behind_[2] = 0;
}

int8_t StallGuard::check(const int16_t duty[3], const Pid pid[3], int32_t toleranceQ4, const int32_t setpoint[3],
                         const int32_t position[3], bool onBed) {
    countdown_ = kCheckTicks;
    uint8_t moved = moved_;
    moved_ = 0;
    if (duty_ == 0)
        return -1;
    const uint8_t slot = slot_ = static_cast<uint8_t>((slot_ + 1) & (kHistory - 1));
    const uint8_t then = static_cast<uint8_t>((slot + kHistory - behindChecks_) & (kHistory - 1));
    for (uint8_t c = 0; c < 3; ++c, moved = static_cast<uint8_t>(moved >> 1)) {
        const int16_t d = duty[c];
        const int32_t e = pid[c].lastErrorQ4();
        const bool commanded = setpoint[c] != lastSetpoint_[c];
        lastSetpoint_[c] = setpoint[c];
        // Counts since the last check (16 bits: a check's few counts; the low halves' difference wraps right).
        const uint16_t p16 = static_cast<uint16_t>(position[c]);
        const int16_t step = static_cast<int16_t>(static_cast<uint16_t>(p16 - lastPosition_[c]));
        lastPosition_[c] = p16;
        // A set point that stood still (nothing is expected to move) or a duty a stuck runner may
        // see: not driven.
        if (!commanded || (d < duty_ && d > -duty_)) {
            driven_[c] = 0;
            behind_[c] = 0;
            continue;
        }
        // Driven with no count since the last check (the last count before it), the runner outside
        // the tolerance (the relay of M303 leaves its column's error as it was): for as many checks in a row.
        if ((moved & 1) != 0 || (e <= toleranceQ4 && e >= -toleranceQ4))
            driven_[c] = 0;
        else if (driven_[c] < 0xFFFF)
            ++driven_[c];
        if (driven_[c] >= (onBed ? bedLimit_ : limit_))
            return static_cast<int8_t>(c);
        // Driven and falling behind (safety.h): the error along the drive, in a row of checks in which
        // it never shrank by more than a count landing, the runner never went faster than at the first
        // and the drive kept its direction.
        const int32_t a = d > 0 ? e : -e;
        const int16_t along = static_cast<int16_t>(a > 0x7FFF ? 0x7FFF : a < -0x7FFF ? -0x7FFF : a);
        const int16_t speed = d > 0 ? step : static_cast<int16_t>(-step);
        const uint8_t bit = static_cast<uint8_t>(1u << c), up = d > 0 ? bit : 0;
        // A new row: the first, the error shrank, the runner went faster, or the drive turned round.
        if (behind_[c] == 0 || along + kSlackQ4 < lastAlong_[c] || speed > behindSpeed_[c] || (behindUp_ & bit) != up) {
            behindUp_ = static_cast<uint8_t>((behindUp_ & ~bit) | up);
            behind_[c] = 0;
            behindSpeed_[c] = speed;
        }
        if (behind_[c] < 0xFF)
            ++behind_[c];
        lastAlong_[c] = along;
        history_[c][slot] = along;
        if (!onBed && behind_[c] > behindChecks_ && along > toleranceQ4 && along - history_[c][then] >= kBehindQ4 &&
            speed + kSlowerCounts <= behindSpeed_[c])
            return static_cast<int8_t>(c);
    }
    return -1;
}

} // namespace fw
} // namespace delta
