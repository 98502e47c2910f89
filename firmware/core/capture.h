// The step-response capture (M1101): one runner's set point steps by S counts, the control tick
// samples the set point, count and duty every R ticks for T ms, then steps back; the main loop
// reports the samples (CAP: lines, docs/protocol.md).
//
// The main loop starts it (start) and reads the samples once done; the control tick takes the
// tick's units once at the mode's entry (enter) and a sample after each PID (sample).
#pragma once

#include <stdint.h>

#include "firmware/core/inlining.h"
#include "firmware/hal/hal.h"

namespace delta {
namespace fw {

// Samples kept (per board: the Mega keeps 64, see its CMakeLists.txt).
#ifndef DELTA_FW_CAPTURE_SAMPLES
#define DELTA_FW_CAPTURE_SAMPLES 500
#endif

class StepCapture {
public:
    static constexpr uint16_t kSamples = DELTA_FW_CAPTURE_SAMPLES;
    struct Sample {
        uint32_t tUs;
        int32_t setpoint, position;
        int16_t output;
    };

    // base: the set point [counts] before the step, step [counts], a sample every decimation
    // ticks, samples of them (1..kSamples); nowUs: the board's microseconds now.
    void start(float base, int32_t step, uint16_t decimation, uint16_t samples, uint32_t nowUs) {
        base_ = base;
        step_ = step;
        decimation_ = decimation;
        target_ = samples;
        count_ = 0;
        tick_ = 0;
        returning_ = false;
        startUs_ = nowUs;
    }
    // Control tick, at the mode's entry: the base in the tick's set-point units (1/4096 count).
    void enter(int32_t baseQ) { baseQ_ = baseQ; }
    // Control tick, after the PID, until returning(): a sample every R ticks of the stepped column's
    // set point (1/4096 count), count and duty. True once the samples are taken: the set point
    // then steps back to the base (baseQ) and the capture is done once it has settled there.
    DELTA_FW_NOINLINE bool sample(Hal& hal, int32_t setpointQ, int32_t position, int16_t duty);

    bool returning() const { return returning_; }
    float base() const { return base_; }
    int32_t baseQ() const { return baseQ_; }
    int32_t step() const { return step_; }
    uint16_t decimation() const { return decimation_; }
    uint16_t count() const { return count_; }
    const Sample& at(uint16_t i) const { return samples_[i]; }

private:
    float base_ = 0;
    int32_t baseQ_ = 0;
    int32_t step_ = 0;
    uint16_t decimation_ = 1, count_ = 0, target_ = 0, tick_ = 0;
    bool returning_ = false;
    uint32_t startUs_ = 0;
    Sample samples_[kSamples];
};

} // namespace fw
} // namespace delta
