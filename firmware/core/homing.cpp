// Homing (G28): see homing.h (the tick's steps are inline there).
#include "firmware/core/homing.h"

namespace delta {
namespace fw {

void Homing::start(const int32_t pos[3], uint32_t now) {
    for (uint8_t i = 0; i < 3; ++i)
        ref_[i] = static_cast<float>(pos[i]);
    phase_ = Phase::Clear;
    mask_ = 0;
    startTick_ = now;
}

void Homing::enter(const Settings& s, const float countsQPerMm[3], const float countsQPerMmTick[3],
                   uint32_t timeoutTicks) {
    timeoutTicks_ = timeoutTicks;
    // One multiply and one conversion each: this tick does the mode's normal work as well.
    for (uint8_t i = 0; i < 3; ++i) {
        fastQ_[i] = toQRaw(s.homingFastMmPerS * countsQPerMmTick[i]);
        slowQ_[i] = toQRaw(s.homingSlowMmPerS * countsQPerMmTick[i]);
        backoffQ_[i] = toQRaw(s.homingBackoffMm * countsQPerMm[i]);
        refQ_[i] = countsToQ(static_cast<int32_t>(ref_[i])); // a count (the G28 start)
    }
    // Half the following-error limit (capped far beyond any travel: no overflow).
    const int32_t lead = s.maxFollowingCounts < 100000 ? s.maxFollowingCounts : 100000;
    leadQ_ = lead * (Pid::kSetpointOne / 2);
}

} // namespace fw
} // namespace delta
