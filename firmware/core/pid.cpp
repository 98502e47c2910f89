// Fixed-point Beauregard-form PID with filtered derivative on measurement, clamped integral, feed-forward and friction.
#include "firmware/core/pid.h"

namespace delta { namespace fw {

namespace {
#if defined(__GNUC__)
#define DELTA_PID_INLINE inline __attribute__((always_inline))
#else
#define DELTA_PID_INLINE inline
#endif

DELTA_PID_INLINE int32_t clampI(int32_t v, int32_t lo, int32_t hi) { return v < lo ? lo : (v > hi ? hi : v); }

// gain · x where the gain fits 16 bits unsigned and x 16 bits signed: the AVR forms this product
// with four MULs inline; a 32×32 product there is a library call. Exact either way.
DELTA_PID_INLINE int32_t mulNarrow(int32_t gain, int32_t x) {
    return static_cast<int32_t>(static_cast<uint16_t>(gain)) * static_cast<int16_t>(x);
}

int32_t toFixed(float v, float scale, int32_t hi) {
    const float s = v * scale;
    if (!(s < static_cast<float>(hi)))
        return hi;
    if (!(s > 0.0f))
        return 0;
    return static_cast<int32_t>(s + 0.5f);
}
} // namespace

void Pid::configure(float kp, float ki, float kd, float dtS, float filterHz, float outMax, float frictionDuty,
                    float feedForward) {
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
    // Feed-forward: feedForward·v [duty] with v = velocityQ12 / 4096 / dt counts/s, i.e.
    // feedForward / dt · 16 in 1/65536 duty per Q12 velocity unit, kept in 16ths (rounding of small
    // gains); it saturates at twice the output limit like P and D.
    // The gain is kept with ffShift_ (0..4) fraction bits, as many as fit 16 bits.
    const float ffScaled = feedForward > 0 ? feedForward / dtS * 16.0f : 0.0f;
    ffShift_ = 4;
    while (ffShift_ > 0 && ffScaled * static_cast<float>(1 << ffShift_) > 65535.0f)
        --ffShift_;
    ffQ_ = toFixed(ffScaled, static_cast<float>(1 << ffShift_), 1L << 26);
    ffSatQ12_ = ffQ_ > 0 ? toFixed(2.0f * outMax * 65536.0f / ffScaled, 1.0f, 1L << 26) : (1L << 26);
    if (ffSatQ12_ < 1)
        ffSatQ12_ = 1;
    if (ffSatQ12_ > (1L << 30) / (ffQ_ > 0 ? ffQ_ : 1))
        ffSatQ12_ = (1L << 30) / (ffQ_ > 0 ? ffQ_ : 1);
    // Which products fit the narrow multiply (gain < 2^16, the other factor's range < 2^15).
    kpNarrow_ = kpQ12_ <= 0xFFFF && pSatQ4_ <= 0x7FFF;
    kiNarrow_ = kiQ20_ <= 0xFFFF;  // × the error clamped to ±4096
    kdNarrow_ = kdQ4_ <= 0xFFFF && dSatQ12_ <= 0x7FFF;
    ffNarrow_ = ffQ_ <= 0xFFFF && ffSatQ12_ <= 0x7FFF;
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

int16_t Pid::update(int32_t setpointQ12, int32_t input, int32_t velocityQ12) {
    const int32_t e = (setpointQ12 >> 8) - input * 16;
    errorQ4_ = e;
    // Integral: sum of ki·e (bumpless gain changes), the fraction kept so small gains still count.
    const int32_t eI = clampI(e, -4096, 4096);
    iFracQ24_ += kiNarrow_ ? mulNarrow(kiQ20_, eI) : kiQ20_ * eI;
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
        dTerm = kdNarrow_ ? mulNarrow(kdQ4_, dQ12) : kdQ4_ * dQ12;
    int32_t pTerm;
    if (e > pSatQ4_)
        pTerm = 2 * outMaxQ16_;
    else if (e < -pSatQ4_)
        pTerm = -2 * outMaxQ16_;
    else
        pTerm = kpNarrow_ ? mulNarrow(kpQ12_, e) : kpQ12_ * e;
    int32_t out = pTerm + iTermQ16_ - dTerm;
    if (velocityQ12 != 0 && ffQ_ != 0) {
        if (velocityQ12 > ffSatQ12_)
            out += 2 * outMaxQ16_;
        else if (velocityQ12 < -ffSatQ12_)
            out -= 2 * outMaxQ16_;
        else
            out += (ffNarrow_ ? mulNarrow(ffQ_, velocityQ12) : ffQ_ * velocityQ12) >> ffShift_;
    }
    // Static friction: outside a ±1.5 count dead band (so the runner does not hunt around its set
    // point) the breakaway duty is added in the direction the loop pushes.
    if (frictionQ16_ > 0 && (e > 24 || e < -24))
        out += out > 0 ? frictionQ16_ : -frictionQ16_;
    outputQ16_ = clampI(out, -outMaxQ16_, outMaxQ16_);
    return static_cast<int16_t>((outputQ16_ + 0x8000) >> 16);
}

} } // namespace delta::fw
