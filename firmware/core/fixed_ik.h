// One column's inverse kinematics in fixed point (integers only), for the servo-rate IK samples of Firmware::tickRun.
//
// drop = H − sqrt(L² − (x − cx)² − (y − cy)²) − z (thesis eq. 5.8–5.10, as Firmware::columnIk), in Q16 mm
// (1/65536 mm), the result in the tick's set-point units (1/4096 count). The square root is not
// computed from scratch: the root w predicted from the last two samples (IK samples are a few ms
// apart, w changes smoothly) is corrected by Newton steps, w += (R − w²) / (2w), with 1/(2w) kept
// as a 16-bit reciprocal refined by its own Newton step every 16 samples (or after a large
// correction); it stops at a step below 1/1024 mm (what is left: the reciprocal's error times
// that step, and 2·step²/w). No history, a value out of range or no convergence within three
// steps: the caller uses the float IK (and seeds the history from its root). Squares and products
// are formed from byte products (AVR assembly, with the portable C as its reference). Accuracy
// against the float IK: tests/firmware/tst_fixed_ik.cpp; the assembly: tools/mega-fixed-ik-check.
// C++14, no float in columnDrop.
#pragma once

#include <stdint.h>
#include <string.h>

namespace delta {
namespace fw {
namespace fik {

constexpr int32_t kMinRoot = (1L << 21) + 64; // w ≥ 32 mm (the reciprocal fits 16 bits)
constexpr int32_t kMaxRoot = 1L << 24;        // w < 256 mm (w² fits 32 bits in Q16)
constexpr int32_t kSettle = 1L << 6;          // a Newton step ≤ 1/1024 mm ends the iteration
constexpr int32_t kMaxDiff = 1L << 23;        // |R − w²| (Q16 mm²) beyond: not a small correction
constexpr int32_t kMaxDrop = 1L << 27;        // |drop| < 2048 mm (· 16 fits 32 bits)

#if defined(__GNUC__)
#define DELTA_FIK_INLINE inline __attribute__((always_inline))
#else
#define DELTA_FIK_INLINE inline
#endif

// a² >> 16 (rounded down), 0 ≤ a < 2^24. (The portable form; the AVR uses the assembly below,
// checked against it by tools/mega-fixed-ik-check.)
DELTA_FIK_INLINE uint32_t sqQ16C(uint32_t a) {
    const uint16_t lo = static_cast<uint16_t>(a);
    const uint16_t hi = static_cast<uint16_t>(a >> 16); // < 256
    return (static_cast<uint32_t>(hi * hi) << 16) + 2u * (static_cast<uint32_t>(hi) * lo) +
           ((static_cast<uint32_t>(lo) * lo) >> 16);
}

// (a · b) >> 16, rounded down, for a signed 32-bit a and an unsigned 16-bit b.
DELTA_FIK_INLINE int32_t mulQ16C(int32_t a, uint16_t b) {
    const int16_t hi = static_cast<int16_t>(a >> 16);
    const uint16_t lo = static_cast<uint16_t>(a);
    return static_cast<int32_t>(hi) * static_cast<int32_t>(b) +
           static_cast<int32_t>((static_cast<uint32_t>(lo) * b) >> 16);
}

#if defined(__AVR__) && !defined(DELTA_FIK_C)
// clang-format off (one instruction a line)
// The 48-bit square from its six byte products; bytes 2..5 kept.
DELTA_FIK_INLINE uint32_t sqQ16(uint32_t a) {
    uint32_t r;
    uint8_t p1, z;
    asm("clr %[z]\n\t"
        "mul %A[a], %A[a]\n\t" // a0²: bits 0..15
        "mov %[p1], r1\n\t"
        "mul %B[a], %B[a]\n\t" // a1²: bits 16..31
        "movw %A[r], r0\n\t"
        "mul %C[a], %C[a]\n\t" // a2²: bits 32..47
        "movw %C[r], r0\n\t"
        "mul %A[a], %B[a]\n\t" // 2·a0·a1: bits 8..24
        "add %[p1], r0\n\tadc %A[r], r1\n\tadc %B[r], %[z]\n\tadc %C[r], %[z]\n\tadc %D[r], %[z]\n\t"
        "add %[p1], r0\n\tadc %A[r], r1\n\tadc %B[r], %[z]\n\tadc %C[r], %[z]\n\tadc %D[r], %[z]\n\t"
        "mul %A[a], %C[a]\n\t" // 2·a0·a2: bits 16..32
        "add %A[r], r0\n\tadc %B[r], r1\n\tadc %C[r], %[z]\n\tadc %D[r], %[z]\n\t"
        "add %A[r], r0\n\tadc %B[r], r1\n\tadc %C[r], %[z]\n\tadc %D[r], %[z]\n\t"
        "mul %B[a], %C[a]\n\t" // 2·a1·a2: bits 24..40
        "add %B[r], r0\n\tadc %C[r], r1\n\tadc %D[r], %[z]\n\t"
        "add %B[r], r0\n\tadc %C[r], r1\n\tadc %D[r], %[z]\n\t"
        "clr __zero_reg__"
        : [r] "=&r"(r), [p1] "=&r"(p1), [z] "=&r"(z)
        : [a] "r"(a)
        : "r0");
    return r;
}
// The 48-bit product a · b from its eight byte products (a's top byte signed); bytes 2..5 kept.
DELTA_FIK_INLINE int32_t mulQ16(int32_t a, uint16_t b) {
    int32_t r;
    uint8_t q1, z;
    asm("clr %[z]\n\t"
        "mul %A[a], %A[b]\n\t" // a0·b0: bits 0..15 (byte 0 takes no other term)
        "mov %[q1], r1\n\t"
        "mul %B[a], %B[b]\n\t" // a1·b1: bits 16..31
        "movw %A[r], r0\n\t"
        "mulsu %D[a], %B[b]\n\t" // a3·b1 (signed): bits 32..47
        "movw %C[r], r0\n\t"
        "mul %A[a], %B[b]\n\t" // a0·b1: bits 8..23
        "add %[q1], r0\n\tadc %A[r], r1\n\tadc %B[r], %[z]\n\tadc %C[r], %[z]\n\tadc %D[r], %[z]\n\t"
        "mul %B[a], %A[b]\n\t" // a1·b0: bits 8..23
        "add %[q1], r0\n\tadc %A[r], r1\n\tadc %B[r], %[z]\n\tadc %C[r], %[z]\n\tadc %D[r], %[z]\n\t"
        "mul %C[a], %A[b]\n\t" // a2·b0: bits 16..31
        "add %A[r], r0\n\tadc %B[r], r1\n\tadc %C[r], %[z]\n\tadc %D[r], %[z]\n\t"
        "mul %C[a], %B[b]\n\t" // a2·b1: bits 24..39
        "add %B[r], r0\n\tadc %C[r], r1\n\tadc %D[r], %[z]\n\t"
        "mulsu %D[a], %A[b]\n\t" // a3·b0 (signed): bits 24..39, C = its sign
        "sbc %D[r], %[z]\n\t"
        "add %B[r], r0\n\tadc %C[r], r1\n\tadc %D[r], %[z]\n\t"
        "clr __zero_reg__"
        : [r] "=&r"(r), [q1] "=&r"(q1), [z] "=&r"(z)
        : [a] "a"(a), [b] "a"(b)
        : "r0");
    return r;
}
// clang-format on
#else
DELTA_FIK_INLINE uint32_t sqQ16(uint32_t a) {
    return sqQ16C(a);
}
DELTA_FIK_INLINE int32_t mulQ16(int32_t a, uint16_t b) {
    return mulQ16C(a, b);
}
#endif

// mm (float) to Q16, rounded half away from zero, from the float's bits (no float arithmetic);
// false when |v| ≥ 2^14 mm or v is not finite.
DELTA_FIK_INLINE bool toQ16(float v, int32_t& out) {
    uint32_t bits;
    memcpy(&bits, &v, sizeof bits);
    // the exponent from the top two bytes (a shift by 23 is a loop of 23 steps on the AVR at -Os)
    const uint8_t b3 = static_cast<uint8_t>(bits >> 24), b2 = static_cast<uint8_t>(bits >> 16);
    const uint8_t e = static_cast<uint8_t>(static_cast<uint8_t>(b3 << 1) | (b2 >> 7));
    if (e < 127 - 18) { // |v| < 2^-17 mm: below half a step (zero, subnormals)
        out = 0;
        return true;
    }
    if (e >= 127 + 14)
        return false;
    const uint32_t m = (bits & 0x7FFFFFul) | 0x800000ul; // |v| = m · 2^(e − 150), · 2^16 = m · 2^(e − 134)
    uint32_t q;
    if (e >= 134) {
        q = m << (e - 134);
    } else {
        uint8_t s = static_cast<uint8_t>(134 - e - 1); // 0..24
        uint32_t t = m;
        if (s >= 16) { // whole bytes first (the AVR moves bytes; a variable shift is a loop of bits)
            t >>= 16;
            s = static_cast<uint8_t>(s - 16);
        }
        if (s >= 8) {
            t >>= 8;
            s = static_cast<uint8_t>(s - 8);
        }
        t >>= s;
        q = (t + 1) >> 1;
    }
    out = (b3 & 0x80) != 0 ? -static_cast<int32_t>(q) : static_cast<int32_t>(q);
    return true;
}

// A column's constants in Q16 (taken once per geometry).
struct Column {
    int32_t cx, cy; // the column's axis less the effector offset [Q16 mm]
    int32_t height; // H [Q16 mm]
    uint32_t link2; // L² [Q16 mm²]
    // set-point units (1/4096 count) per Q16 mm = (k12 + k2 / 2^16) / 2^12 (exact for a float below 16)
    uint16_t k12, k2;
};

// The root of the last sample, its change from the one before (0 when unknown or beyond 16 bits),
// the reciprocal ≈ 2^37 / w and the samples since it was refined (it is every 16 samples: a
// reciprocal a few per cent off only slows the convergence of a step that is tiny anyway).
struct State {
    int32_t w;
    int16_t dw;
    uint16_t inv;
    uint8_t age;
};

// The constants from the float geometry; false when it is outside the fixed path's ranges
// (the float IK is then used throughout).
inline bool setColumn(Column& k, float cx, float cy, float heightMm, float linkMm, float countsQPerMm) {
    const float link2 = linkMm * linkMm;
    if (!(linkMm > 0.0f && linkMm < 255.0f && countsQPerMm > 0.0f && countsQPerMm < 16.0f * 65536.0f))
        return false;
    if (!toQ16(cx, k.cx) || !toQ16(cy, k.cy) || !toQ16(heightMm, k.height))
        return false;
    k.link2 = static_cast<uint32_t>(link2 * 65536.0f + 0.5f);
    const float kq = countsQPerMm * (1.0f / 16.0f); // · 2^12: exact (a power of two), < 65536
    const uint16_t k12 = static_cast<uint16_t>(kq);
    const float f = (kq - static_cast<float>(k12)) * 65536.0f + 0.5f; // exact but for the last bit
    k.k12 = k12;
    k.k2 = f >= 65535.0f ? 65535u : static_cast<uint16_t>(f);
    return true;
}

// One refinement of inv ≈ 2^37 / w: inv · (2 − w · inv / 2^37); false when inv is too far off.
DELTA_FIK_INLINE bool refine(uint16_t& inv, int32_t w) {
    const int32_t q = mulQ16(w, inv); // w · inv / 2^16 ≈ 2^21
    if (q <= 0 || q >= (1L << 22))
        return false;
    const int32_t r = mulQ16((1L << 22) - q, inv) >> 5;
    if (r <= 0 || r > 0xFFFF)
        return false;
    inv = static_cast<uint16_t>(r);
    return true;
}

// The history from a float IK's root [mm]: false when it is outside the fixed path's range.
inline bool seed(State& s, float rootMm) {
    int32_t w;
    if (!toQ16(rootMm, w) || w < kMinRoot || w >= kMaxRoot)
        return false;
    s.w = w;
    s.dw = 0;
    s.age = 0;
    s.inv = static_cast<uint16_t>(137438953472.0f / static_cast<float>(w) + 0.5f); // 2^37 / w (< 65535)
    return true;
}

// The column's set point [1/4096 count] for the point p [Q16 mm] from the history s (updated);
// false (s and targetQ unchanged): use the float IK. (fixed_ik.cpp)
bool columnDrop(const Column& k, State& s, const int32_t p[3], int32_t& targetQ);

} // namespace fik
} // namespace fw
} // namespace delta
