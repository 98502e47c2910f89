// Fixed-point Beauregard-form PID with filtered derivative on measurement, clamped integral, feed-forward and friction.
#include "firmware/core/pid.h"

namespace delta { namespace fw {

namespace {
int32_t clampI(int32_t v, int32_t lo, int32_t hi) { return v < lo ? lo : (v > hi ? hi : v); }

int32_t toFixed(float v, float scale, int32_t hi) {
    const float s = v * scale;
    if (!(s < static_cast<float>(hi)))
        return hi;
    if (!(s > 0.0f))
        return 0;
    return static_cast<int32_t>(s + 0.5f);
}
} // namespace

void Pid::configure(float kp, float ki, float kd, float dtS, float filterHz, float outMax, float frictionDuty) {
    outMaxQ16_ = toFixed(outMax, 65536.0f, 32767L << 16);
    frictionQ16_ = toFixed(frictionDuty, 65536.0f, outMaxQ16_);
    kpQ12_ = toFixed(kp, 4096.0f, 1L << 26);
    // P saturates beyond the error where kp·e reaches twice the limit: kpQ12·eQ4 stays < 2^26.
    pSatQ4_ = kp > 0 ? toFixed(2.0f * outMax / kp, 16.0f, 1L << 22) : (1L << 22);
    if (pSatQ4_ < 1)
        pSatQ4_ = 1;
    kiQ20_ = toFixed(ki * dtS, 1048576.0f, 1L << 18);  // the sample time folded into the gain
    const float kdRate = kd / dtS;                       // duty per (count per sample)
    kdQ4_ = toFixed(kdRate, 16.0f, 1L << 24);
    dSatQ12_ = kdRate > 0 ? toFixed(2.0f * outMax / kdRate, 4096.0f, 1L << 26) : (1L << 26);
    if (dSatQ12_ < 1)
        dSatQ12_ = 1;
    // First-order low-pass: alpha = dt / (dt + 1/(2π fc)).
    const float tau = filterHz > 0 ? 1.0f / (6.2831853f * filterHz) : 0.0f;
    alphaQ8_ = toFixed(dtS / (dtS + tau), 256.0f, 256);
    if (alphaQ8_ < 1)
        alphaQ8_ = 1;
    iTermQ16_ = clampI(iTermQ16_, -outMaxQ16_, outMaxQ16_);
}

void Pid::reset(int32_t input, float output) {
    lastInput_ = input;
    dFiltQ16_ = 0;
    iFracQ24_ = 0;
    const float o = output < 0 ? -output : output;
    const int32_t q = toFixed(o, 65536.0f, outMaxQ16_);
    iTermQ16_ = output < 0 ? -q : q;
    outputQ16_ = iTermQ16_;
}

int16_t Pid::update(float setpoint, int32_t input, float feedForward) {
    const int32_t e = static_cast<int32_t>(setpoint * 16.0f) - input * 16;
    errorQ4_ = e;
    // Integral: sum of ki·e (bumpless gain changes), the fraction kept so small gains still count.
    iFracQ24_ += kiQ20_ * clampI(e, -4096, 4096);
    iTermQ16_ = clampI(iTermQ16_ + (iFracQ24_ >> 8), -outMaxQ16_, outMaxQ16_);
    iFracQ24_ &= 0xFF;
    // Derivative on measurement, low-pass filtered (counts per sample, 1/65536).
    const int32_t dIn = clampI(input - lastInput_, -1024, 1024);
    lastInput_ = input;
    dFiltQ16_ += ((dIn * 65536 - dFiltQ16_) >> 8) * alphaQ8_;
    const int32_t dQ12 = dFiltQ16_ >> 4;
    int32_t dTerm;
    if (dQ12 > dSatQ12_)
        dTerm = 2 * outMaxQ16_;
    else if (dQ12 < -dSatQ12_)
        dTerm = -2 * outMaxQ16_;
    else
        dTerm = kdQ4_ * dQ12;
    int32_t pTerm;
    if (e > pSatQ4_)
        pTerm = 2 * outMaxQ16_;
    else if (e < -pSatQ4_)
        pTerm = -2 * outMaxQ16_;
    else
        pTerm = kpQ12_ * e;
    int32_t out = pTerm + iTermQ16_ - dTerm;
    if (feedForward != 0.0f) {
        const float ffMax = 2.0f * static_cast<float>(outMaxQ16_ >> 16);
        const float ff = feedForward > ffMax ? ffMax : (feedForward < -ffMax ? -ffMax : feedForward);
        out += static_cast<int32_t>(ff * 65536.0f);
    }
    // Static friction: outside a ±1.5 count dead band (so the runner does not hunt around its set
    // point) the breakaway duty is added in the direction the loop pushes.
    if (frictionQ16_ > 0 && (e > 24 || e < -24))
        out += out > 0 ? frictionQ16_ : -frictionQ16_;
    outputQ16_ = clampI(out, -outMaxQ16_, outMaxQ16_);
    return static_cast<int16_t>((outputQ16_ + 0x8000) >> 16);
}

} } // namespace delta::fw
