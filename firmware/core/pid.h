// Position PID of one column in Brett Beauregard's "improved beginner's PID" form.
//
// (B. Beauregard, "Improving the Beginner's PID", 2011): fixed sample time folded into the gains,
// derivative on measurement (no kick on set-point steps) through a first-order low-pass filter,
// the integral kept as a sum of ki·e so gain changes are bumpless, the integral clamped to the
// output limits (anti-windup), output limits, and a bumpless enable that starts the integral
// at the current output. Plus velocity feed-forward and optional static-friction compensation.
#pragma once

#include <stdint.h>

namespace delta { namespace fw {

class Pid {
public:
    // kp [out/count], ki [out/(count·s)], kd [out/(count/s)], dt [s], filterHz: derivative low-pass.
    void configure(float kp, float ki, float kd, float dtS, float filterHz, float outMax);
    // Bumpless enable: the loop continues from `output` with the measurement `input`.
    void reset(float input, float output);
    // One sample. feedForward is added before limiting; friction (breakaway duty) is added in the
    // direction of the output while the error is over 1.5 counts.
    float update(float setpoint, float input, float feedForward, float friction);

    // The measurement's zero moved by delta (re-homing): shift the stored input so the derivative
    // sees no jump; integral and output are untouched.
    void shiftInput(float delta) { lastInput_ += delta; }

    float integral() const { return iTerm_; }
    float lastOutput() const { return output_; }

private:
    float kp_ = 0, kiDt_ = 0, kdRate_ = 0, alpha_ = 1, outMax_ = 255;
    float iTerm_ = 0, lastInput_ = 0, dFiltered_ = 0, output_ = 0;
};

} } // namespace delta::fw
