// The relay autotune (M303): see autotune.h.
#include "firmware/core/autotune.h"

namespace delta {
namespace fw {

namespace {
float absf(float v) {
    return v < 0 ? -v : v;
}
} // namespace

RelayTune::Step RelayTune::tick(int32_t p, uint32_t now, int32_t maxFollowingCounts, uint32_t limitTicks) {
    // The output is ±S around the held set point; the limit cycle's amplitude a and period Tu give Ku = 4S/(π a).
    const float e = center_ - static_cast<float>(p);
    if (p > max_)
        max_ = p;
    if (p < min_)
        min_ = p;
    if (high_ && e < -hysteresis_) {
        high_ = false;
    } else if (!high_ && e > hysteresis_) {
        high_ = true;
        if (lastRise_ != 0) {
            if (cycles_ > 0) { // the first cycle is a transient: not measured
                periodSum_ += static_cast<float>(now - lastRise_);
                amplitudeSum_ += 0.5f * static_cast<float>(max_ - min_);
            }
            ++cycles_;
        }
        lastRise_ = now;
        max_ = min_ = p;
    }
    if (absf(e) > static_cast<float>(maxFollowingCounts))
        return Step::Diverged;
    if (now - startTick_ > limitTicks)
        return Step::NoOscillation;
    return cycles_ > cyclesWanted_ ? Step::Done : Step::Running;
}

bool RelayTune::sampleDue(uint32_t now) {
    if (sampleTicks_ == 0 || static_cast<int32_t>(now - nextSampleTick_) < 0)
        return false;
    nextSampleTick_ = now + sampleTicks_;
    return true;
}

} // namespace fw
} // namespace delta
