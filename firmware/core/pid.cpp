// Fixed-point Beauregard-form PID with filtered derivative on measurement, clamped integral, feed-forward and friction.
#include "firmware/core/pid.h"

#include <stddef.h>

namespace delta {
namespace fw {

namespace {
#if defined(__GNUC__)
#define DELTA_PID_INLINE inline __attribute__((always_inline))
#else
#define DELTA_PID_INLINE inline
#endif

DELTA_PID_INLINE int32_t clampI(int32_t v, int32_t lo, int32_t hi) {
    return v < lo ? lo : (v > hi ? hi : v);
}

// gain · x where the gain fits 16 bits unsigned and x 16 bits signed: the AVR forms this product
// with four MULs inline; a 32×32 product there is a library call. Exact either way.
DELTA_PID_INLINE int32_t mulNarrow(int32_t gain, int32_t x) {
    return static_cast<int32_t>(static_cast<uint16_t>(gain)) * static_cast<int16_t>(x);
}

// u16 × s16 → s32, and the low 32 bits of s32 × u8: exact products. On the AVR as MUL/MULSU
// sequences (avr-gcc 5.4 turns the plain C forms into 32 × 32 or 16 × 32 library calls).
// clang-format off (one instruction a line)
#if defined(__AVR__)
DELTA_PID_INLINE int32_t mulUS(uint16_t a, int16_t b) {
    int32_t r;
    uint8_t z;
    asm("clr %[z]"
        "\n\t"
        "mulsu %B[b], %B[a]"
        "\n\t" // bH·aH: bits 16..31, signed
        "movw %C[r], r0"
        "\n\t"
        "mul %A[a], %A[b]"
        "\n\t" // aL·bL: bits 0..15
        "movw %A[r], r0"
        "\n\t"
        "mul %B[a], %A[b]"
        "\n\t" // aH·bL: bits 8..23, unsigned
        "add %B[r], r0"
        "\n\t"
        "adc %C[r], r1"
        "\n\t"
        "adc %D[r], %[z]"
        "\n\t"
        "mulsu %B[b], %A[a]"
        "\n\t" // bH·aL: bits 8..23, signed (C = its sign)
        "sbc %D[r], %[z]"
        "\n\t"
        "add %B[r], r0"
        "\n\t"
        "adc %C[r], r1"
        "\n\t"
        "adc %D[r], %[z]"
        "\n\t"
        "clr __zero_reg__"
        : [r] "=&r"(r), [z] "=&r"(z)
        : [a] "a"(a), [b] "a"(b)
        : "r0");
    return r;
}
DELTA_PID_INLINE int32_t mulS32U8(int32_t t, uint8_t a) {
    int32_t r;
    uint8_t z;
    asm("clr %[z]"
        "\n\t"
        "mul %A[t], %[a]"
        "\n\t" // t0·a: bits 0..15
        "movw %A[r], r0"
        "\n\t"
        "mul %C[t], %[a]"
        "\n\t" // t2·a: bits 16..31
        "movw %C[r], r0"
        "\n\t"
        "mul %B[t], %[a]"
        "\n\t" // t1·a: bits 8..23
        "add %B[r], r0"
        "\n\t"
        "adc %C[r], r1"
        "\n\t"
        "adc %D[r], %[z]"
        "\n\t"
        "mul %D[t], %[a]"
        "\n\t" // t3·a: bits 24..31 (the rest is beyond 32 bits)
        "add %D[r], r0"
        "\n\t"
        "clr __zero_reg__"
        : [r] "=&r"(r), [z] "=&r"(z)
        : [t] "r"(t), [a] "r"(a)
        : "r0");
    return r;
}
#else
DELTA_PID_INLINE int32_t mulUS(uint16_t a, int16_t b) {
    return static_cast<int32_t>(a) * static_cast<int32_t>(b);
}
DELTA_PID_INLINE int32_t mulS32U8(int32_t t, uint8_t a) {
    return static_cast<int32_t>(static_cast<uint32_t>(t) * a);
}
#endif
// clang-format on

// t · a for the filter's alpha (1..256), exact (the product fits 32 bits).
DELTA_PID_INLINE int32_t mulAlpha(int32_t t, uint16_t alpha) {
    return alpha >= 256 ? static_cast<int32_t>(static_cast<uint32_t>(t) << 8)
                        : mulS32U8(t, static_cast<uint8_t>(alpha));
}

DELTA_PID_INLINE int16_t clamp16(int32_t v, int16_t limit) {
    return v > limit ? limit : (v < -limit ? static_cast<int16_t>(-limit) : static_cast<int16_t>(v));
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
#if DELTA_PID_ASM
    // The assembly update addresses the members at these offsets.
    static_assert(
        offsetof(Pid, narrow_) == 0 && offsetof(Pid, ffShift_) == 1 && offsetof(Pid, iFracQ24_) == 2 &&
            offsetof(Pid, pSat16_) == 3 && offsetof(Pid, dSat16_) == 5 && offsetof(Pid, ffSat16_) == 7 &&
            offsetof(Pid, alpha16_) == 9 && offsetof(Pid, kpQ12_) == 11 && offsetof(Pid, kiQ20_) == 15 &&
            offsetof(Pid, kdQ4_) == 19 && offsetof(Pid, outMaxQ16_) == 27 && offsetof(Pid, frictionQ16_) == 31 &&
            offsetof(Pid, ffQ_) == 35 && offsetof(Pid, iTermQ16_) == 39 && offsetof(Pid, lastInput_) == 43 &&
            offsetof(Pid, dFiltQ16_) == 47 && offsetof(Pid, outputQ16_) == 51 && offsetof(Pid, errorQ4_) == 55,
        "Pid's layout changed: update the assembly in pid_avr.cpp");
#endif
    outMaxQ16_ = toFixed(outMax, 65536.0f, 32767L << 16);
    frictionQ16_ = toFixed(frictionDuty, 65536.0f, outMaxQ16_);
    kpQ12_ = toFixed(kp, 4096.0f, 1L << 26);
    // P saturates beyond the error where kp·e reaches twice the limit: kpQ12·eQ4 stays < 2^26.
    pSatQ4_ = kp > 0 ? toFixed(2.0f * outMax / kp, 16.0f, 1L << 22) : (1L << 22);
    if (pSatQ4_ < 1)
        pSatQ4_ = 1;
    kiQ20_ = toFixed(ki * dtS, 1048576.0f, 1L << 18); // the sample time folded into the gain
    const float kdRate = kd / dtS;                    // duty per (count per sample)
    kdQ4_ = toFixed(kdRate, 16.0f, 1L << 24);
    dSatQ12_ = kdRate > 0 ? toFixed(2.0f * outMax / kdRate, 4096.0f, 1L << 26) : (1L << 26);
    if (dSatQ12_ < 1)
        dSatQ12_ = 1;
    // First-order low-pass: alpha = dt / (dt + 1/(2π fc)).
    const float tau = filterHz > 0 ? 1.0f / (6.2831853f * filterHz) : 0.0f;
    alphaQ8_ = toFixed(dtS / (dtS + tau), 256.0f, 256);
    if (alphaQ8_ < 1)
        alphaQ8_ = 1;
    alpha16_ = static_cast<uint16_t>(alphaQ8_);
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
    kiNarrow_ = kiQ20_ <= 0xFFFF; // × the error clamped to ±4096
    kdNarrow_ = kdQ4_ <= 0xFFFF && dSatQ12_ <= 0x7FFF;
    ffNarrow_ = ffQ_ <= 0xFFFF && ffSatQ12_ <= 0x7FFF;
    // update's 16-bit path: every product 16 × 16 bits and every saturation limit below 0x7FFF.
    narrow_ = kpNarrow_ && kiNarrow_ && kdNarrow_ && (ffNarrow_ || ffQ_ == 0) && pSatQ4_ < 0x7FFF &&
              dSatQ12_ < 0x7FFF && (ffQ_ == 0 || ffSatQ12_ < 0x7FFF);
    pSat16_ = static_cast<int16_t>(narrow_ ? pSatQ4_ : 0);
    dSat16_ = static_cast<int16_t>(narrow_ ? dSatQ12_ : 0);
    ffSat16_ = static_cast<int16_t>(narrow_ && ffQ_ != 0 ? ffSatQ12_ : 0);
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

// Every gain fits 16 bits (the factory and thesis gains do): the same arithmetic as updateWide,
// with 16 × 16-bit products and the integral's fraction in a byte (it is below 256 between samples).
// On the AVR the assembly of pid_avr.cpp replaces it (this one is its reference: DELTA_PID_C_UPDATE).
#if !DELTA_PID_ASM
int16_t Pid::update(int32_t setpointQ12, int32_t input, int32_t velocityQ12) {
    if (!narrow_)
        return updateWide(setpointQ12, input, velocityQ12);
    const int32_t e32 = (setpointQ12 >> 8) - times16(input);
    errorQ4_ = e32;
    // The error, the filtered derivative and the velocity as 16 bits, saturated at ±0x7FFF: every
    // saturation limit is below that (narrow_), so the saturated value saturates the term as well.
    const int16_t e = clamp16(e32, 0x7FFF);
    const int32_t outMax = outMaxQ16_;
    // Integral (|e| clamped to 4096: ki·e fits 28 bits).
    const int16_t eI = e > 4096 ? 4096 : (e < -4096 ? -4096 : e);
    const int32_t acc = static_cast<int32_t>(iFracQ24_) + mulUS(static_cast<uint16_t>(kiQ20_), eI);
    iFracQ24_ = static_cast<uint8_t>(acc);
    int32_t iTerm = iTermQ16_ + (acc >> 8);
    if (iTerm > outMax)
        iTerm = outMax;
    else if (iTerm < -outMax)
        iTerm = -outMax;
    iTermQ16_ = iTerm;
    // Derivative on measurement, low-pass filtered: alpha (1..256) times a 20-bit difference.
    const int16_t dIn = clamp16(input - lastInput_, 1024);
    lastInput_ = input;
    const int32_t dFilt = dFiltQ16_ + mulAlpha((static_cast<int32_t>(dIn) * 65536 - dFiltQ16_) >> 8, alpha16_);
    dFiltQ16_ = dFilt;
    const int16_t dQ12 = clamp16(floorDiv16(dFilt), 0x7FFF);
    int32_t out = iTerm;
    if (dQ12 > dSat16_)
        out -= 2 * outMax;
    else if (dQ12 < -dSat16_)
        out += 2 * outMax;
    else
        out -= mulUS(static_cast<uint16_t>(kdQ4_), dQ12);
    if (e > pSat16_)
        out += 2 * outMax;
    else if (e < -pSat16_)
        out -= 2 * outMax;
    else
        out += mulUS(static_cast<uint16_t>(kpQ12_), e);
    if (velocityQ12 != 0 && ffSat16_ != 0) { // (ffSat16_ is 0 exactly when ffQ_ is, here)
        const int16_t v = clamp16(velocityQ12, 0x7FFF);
        if (v > ffSat16_)
            out += 2 * outMax;
        else if (v < -ffSat16_)
            out -= 2 * outMax;
        else {
            // >> ffShift_ (0..4) as unrolled shifts (a variable shift is a loop on the AVR).
            int32_t f = mulUS(static_cast<uint16_t>(ffQ_), v);
            const uint8_t shift = ffShift_;
            if (shift & 4)
                f = floorDiv16(f);
            if (shift & 2)
                f >>= 2;
            if (shift & 1)
                f >>= 1;
            out += f;
        }
    }
    if (frictionQ16_ > 0 && (e > 24 || e < -24))
        out += out > 0 ? frictionQ16_ : -frictionQ16_;
    if (out > outMax)
        out = outMax;
    else if (out < -outMax)
        out = -outMax;
    outputQ16_ = out;
    return static_cast<int16_t>((out + 0x8000) >> 16);
}
#endif
// (With DELTA_PID_ASM, Pid::update is the assembly of pid_avr.cpp, this function step for step.)

int16_t Pid::updateWide(int32_t setpointQ12, int32_t input, int32_t velocityQ12) {
    const int32_t e = (setpointQ12 >> 8) - input * 16;
    errorQ4_ = e;
    // Integral: sum of ki·e (bumpless gain changes), the fraction kept so small gains still count.
    const int32_t eI = clampI(e, -4096, 4096);
    const int32_t acc = static_cast<int32_t>(iFracQ24_) + (kiNarrow_ ? mulNarrow(kiQ20_, eI) : kiQ20_ * eI);
    iTermQ16_ = clampI(iTermQ16_ + (acc >> 8), -outMaxQ16_, outMaxQ16_);
    iFracQ24_ = static_cast<uint8_t>(acc & 0xFF);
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
} // namespace fw
} // namespace delta
