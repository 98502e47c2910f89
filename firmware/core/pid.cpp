// Beauregard-form PID with filtered derivative on measurement, clamped integral and feed-forward.
#include "firmware/core/pid.h"

namespace delta { namespace fw {

namespace {
float clamp(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }
} // namespace

void Pid::configure(float kp, float ki, float kd, float dtS, float filterHz, float outMax) {
    kp_ = kp;
    kiDt_ = ki * dtS;     // the sample time folded into the gains (fixed-rate tick)
    kdRate_ = kd / dtS;
    outMax_ = outMax;
    // First-order low-pass: alpha = dt / (dt + 1/(2π fc)).
    const float tau = filterHz > 0 ? 1.0f / (6.2831853f * filterHz) : 0.0f;
    alpha_ = dtS / (dtS + tau);
    iTerm_ = clamp(iTerm_, -outMax_, outMax_);
}

void Pid::reset(float input, float output) {
    lastInput_ = input;
    dFiltered_ = 0;
    iTerm_ = clamp(output, -outMax_, outMax_);
    output_ = output;
}

float Pid::update(float setpoint, float input, float feedForward, float friction) {
    const float error = setpoint - input;
    iTerm_ = clamp(iTerm_ + kiDt_ * error, -outMax_, outMax_);
    dFiltered_ += alpha_ * ((input - lastInput_) - dFiltered_);
    lastInput_ = input;
    float out = kp_ * error + iTerm_ - kdRate_ * dFiltered_ + feedForward;
    // Static friction: outside a ±1.5 count dead band (so the runner does not hunt around its set
    // point) the breakaway duty is added in the direction the loop pushes.
    if (friction > 0 && (error > 1.5f || error < -1.5f))
        out += out > 0 ? friction : -friction;
    output_ = clamp(out, -outMax_, outMax_);
    return output_;
}

} } // namespace delta::fw
