// Position PID of one column in Brett Beauregard's "improved beginner's PID" form, in fixed point.
//
// (B. Beauregard, "Improving the Beginner's PID", 2011): fixed sample time folded into the gains,
// derivative on measurement (no kick on set-point steps) through a first-order low-pass filter,
// the integral kept as a sum of ki·e so gain changes are bumpless, the integral clamped to the
// output limits (anti-windup), output limits, and a bumpless enable that starts the integral
// at the current output. Plus velocity feed-forward and optional static-friction compensation.
//
// Integer arithmetic (the ATmega2560 has no FPU: a float PID costs ~2200 cycles a column there):
// error in 1/16 count, terms in 1/65536 duty, set points in 1/4096 count. Gains are converted once
// in configure(). Ranges:
// P and D saturate (at twice the output limit) instead of overflowing; the integrator takes at
// most a 256-count error per sample; ki·dt is kept in 2^-20 steps (the thesis' Ki 0.001 at 1 kHz
// becomes 1/2^20 per count-sample, 4.6 % low).
#pragma once

#include <stdint.h>

// Pid::update in AVR assembly (pid_avr.cpp) on the AVR, unless DELTA_PID_C_UPDATE asks for the C.
#if defined(__AVR__) && !defined(DELTA_PID_C_UPDATE)
#define DELTA_PID_ASM 1
#else
#define DELTA_PID_ASM 0
#endif

namespace delta {
namespace fw {

#if defined(__GNUC__)
#define DELTA_PID_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define DELTA_PID_ALWAYS_INLINE inline
#endif

// v · 16 and v / 16 (rounded down): on the AVR four unrolled shifts (avr-gcc -Os makes a loop).
DELTA_PID_ALWAYS_INLINE int32_t times16(int32_t v) {
#if defined(__AVR__)
    asm("lsl %A0\n\trol %B0\n\trol %C0\n\trol %D0\n\t"
        "lsl %A0\n\trol %B0\n\trol %C0\n\trol %D0\n\t"
        "lsl %A0\n\trol %B0\n\trol %C0\n\trol %D0\n\t"
        "lsl %A0\n\trol %B0\n\trol %C0\n\trol %D0"
        : "+r"(v));
    return v;
#else
    return v * 16;
#endif
}
DELTA_PID_ALWAYS_INLINE int32_t floorDiv16(int32_t v) {
#if defined(__AVR__)
    asm("asr %D0\n\tror %C0\n\tror %B0\n\tror %A0\n\t"
        "asr %D0\n\tror %C0\n\tror %B0\n\tror %A0\n\t"
        "asr %D0\n\tror %C0\n\tror %B0\n\tror %A0\n\t"
        "asr %D0\n\tror %C0\n\tror %B0\n\tror %A0"
        : "+r"(v));
    return v;
#else
    return v >> 4;
#endif
}

class Pid {
public:
    // Set points and their velocity are in 1/4096 count (Q12): kSetpointOne is one count.
    static constexpr int32_t kSetpointOne = 4096;

    // kp [duty/count], ki [duty/(count·s)], kd [duty/(count/s)], dt [s], filterHz: derivative
    // low-pass, outMax: duty limit, frictionDuty: breakaway duty added outside a ±1.5 count band,
    // feedForward [duty/(count/s)] of the set point's velocity. The float gains (settings, M301)
    // are converted here once; update() is integer only.
    void configure(float kp, float ki, float kd, float dtS, float filterHz, float outMax, float frictionDuty,
                   float feedForward);
    // Bumpless enable: the loop continues from `output` with the measurement `input`.
    void reset(int32_t input, float output);
    // The measurement's zero moved by delta (re-homing): the derivative sees no jump.
    void shiftInput(int32_t delta) { lastInput_ += delta; }
    // One sample: set point [1/4096 count], measurement [counts], the set point's velocity
    // [1/4096 count per sample] for the feed-forward → duty.
    int16_t update(int32_t setpointQ12, int32_t input, int32_t velocityQ12);

    // In position (the firmware's drive off at a standstill): at rest at `input`, as reset(input, 0)
    // in integers (no float on the AVR's tick), the error still reported.
    void rest(int32_t input, int32_t errorQ4) {
        lastInput_ = input;
        errorQ4_ = errorQ4;
        dFiltQ16_ = 0;
        iFracQ24_ = 0;
        iTermQ16_ = 0;
        outputQ16_ = 0;
    }

    int32_t lastErrorQ4() const { return errorQ4_; } // set point − input, 1/16 count
    float integral() const { return static_cast<float>(iTermQ16_) / 65536.0f; }
    float lastOutput() const { return static_cast<float>(outputQ16_) / 65536.0f; }

private:
    int16_t updateWide(int32_t setpointQ12, int32_t input, int32_t velocityQ12); // a gain beyond 16 bits

    // update's state and constants first: the AVR reaches the first 64 bytes of the object with
    // one displacement load or store each (beyond that, the pointer is moved first).
    bool narrow_ = false; // every product and limit fits update's 16-bit path (configure)
    uint8_t ffShift_ = 0;
    uint8_t iFracQ24_ = 0; // the integral below 1/65536 duty, 2^-24 steps (0..255 between samples)
    // the saturation limits below, for the 16-bit path (ffSat16_ is 0 exactly when ffQ_ is)
    int16_t pSat16_ = 0, dSat16_ = 0, ffSat16_ = 0;
    uint16_t alpha16_ = 256; // alphaQ8_ (1..256) for the 16-bit path
    int32_t kpQ12_ = 0, kiQ20_ = 0, kdQ4_ = 0, alphaQ8_ = 256;
    int32_t outMaxQ16_ = 255L << 16, frictionQ16_ = 0;
    int32_t ffQ_ = 0; // feed-forward: 1/65536 duty per (1/4096 count per sample), 2^-ffShift_
    int32_t iTermQ16_ = 0, lastInput_ = 0, dFiltQ16_ = 0, outputQ16_ = 0, errorQ4_ = 0;
    int32_t pSatQ4_ = 0, dSatQ12_ = 0, ffSatQ12_ = 0;
    bool kpNarrow_ = false, kiNarrow_ = false, kdNarrow_ = false, ffNarrow_ = false; // 16-bit products fit
};

} // namespace fw
} // namespace delta
