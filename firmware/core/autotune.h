// The relay autotune (M303): a relay with hysteresis drives one runner about its held set point,
// and the limit cycle it settles into gives the PID gains (Åström & Hägglund 1984, Ziegler–Nichols).
//
// The main loop starts it (start) and reads its result (result); the control tick drives the relay
// (duty) and steps it with the runner's count (tick). Floats: an autotune runs alone, not beside a motion.
#pragma once

#include <stdint.h>

namespace delta {
namespace fw {

class RelayTune {
public:
    enum class Step : uint8_t { Running, Done, Diverged, NoOscillation };
    // Ku = 4 S / (π a) from the mean amplitude a [counts] and period Tu [s] of the measured cycles
    // (the first one is a transient, not measured); kp, ki, kd: Ziegler–Nichols (classic PID).
    struct Result {
        float ku, tuS, amplitude, kp, ki, kd;
    };

    // relayDuty S, hysteresis H [counts] about center (the held set point [counts]), cycles N to
    // measure; position: the runner's count now; sampleTicks: M303 R in ticks (0: no samples).
    void start(float relayDuty, float hysteresis, uint8_t cycles, float center, int32_t position, uint32_t now,
               uint16_t sampleTicks);
    // Control tick, with the runner's count: Done once N cycles are measured; Diverged when the
    // runner is further than maxFollowingCounts from the center; NoOscillation after limitTicks.
    Step tick(int32_t position, uint32_t now, int32_t maxFollowingCounts, uint32_t limitTicks);
    // The relay's output now (the tick writes it as the runner's duty).
    int16_t duty() const { return duty(high_); }
    int16_t duty(bool high) const { return static_cast<int16_t>(high ? relay_ : -relay_); }
    bool high() const { return high_; }
    float center() const { return center_; }
    uint32_t startTick() const { return startTick_; }
    // Main loop: a sample of the oscillation is due (M303 R); the next one is then R later.
    bool sampleDue(uint32_t now);
    Result result(float tickS) const;

private:
    float relay_ = 0, hysteresis_ = 0, center_ = 0;
    uint8_t cyclesWanted_ = 0, cycles_ = 0;
    bool high_ = true;
    int32_t max_ = 0, min_ = 0;
    uint32_t lastRise_ = 0, startTick_ = 0;
    float amplitudeSum_ = 0, periodSum_ = 0;
    // M303 R<ms>: the main loop reports the relay's position and output every sampleTicks_
    // (0: no samples), so that a host can plot the oscillation as it happens.
    uint16_t sampleTicks_ = 0;
    uint32_t nextSampleTick_ = 0;
};

// (Inline: each is called once, and the Mega's flash is tight.)
inline void RelayTune::start(float relayDuty, float hysteresis, uint8_t cycles, float center, int32_t position,
                             uint32_t now, uint16_t sampleTicks) {
    relay_ = relayDuty;
    hysteresis_ = hysteresis;
    cyclesWanted_ = cycles;
    cycles_ = 0;
    center_ = center;
    high_ = true;
    lastRise_ = 0;
    max_ = min_ = position;
    amplitudeSum_ = periodSum_ = 0;
    startTick_ = now;
    sampleTicks_ = sampleTicks;
    nextSampleTick_ = now;
}

inline RelayTune::Result RelayTune::result(float tickS) const {
    Result r;
    const uint8_t n = static_cast<uint8_t>(cycles_ - 1);
    r.amplitude = amplitudeSum_ / n; // counts
    r.tuS = periodSum_ / n * tickS;  // s
    r.ku = r.amplitude > 0 ? 4.0f * relay_ / (3.14159265f * r.amplitude) : 0.0f;
    // Ziegler–Nichols (classic PID): Kp = 0.6 Ku, Ti = Tu/2, Td = Tu/8.
    r.kp = 0.6f * r.ku;
    r.ki = r.tuS > 0 ? 2.0f * r.kp / r.tuS : 0.0f;
    r.kd = r.kp * r.tuS / 8.0f;
    return r;
}

} // namespace fw
} // namespace delta
