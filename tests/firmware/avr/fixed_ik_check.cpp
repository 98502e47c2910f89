// Runs in simavr (tools/mega-fixed-ik-check): the fixed-point IK's AVR assembly (fixed_ik.h) against exact
// 64-bit products, and fik::columnDrop with it against the same function built with the portable C
// primitives (fixed_ik_reference.cpp) along straight moves sampled every 8 ms. Prints the counts on UART0.
#include "avr_check_io.h"

#include <avr/io.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "firmware/core/fixed_ik.h"

extern "C" bool refColumnDrop(const void* k, void* s, const int32_t p[3], int32_t* targetQ);

namespace fik = delta::fw::fik;

namespace {
using avrcheck::num;
using avrcheck::put;
using avrcheck::str;
uint32_t rng = 0x2468ACE1u;
uint32_t next() {
    return avrcheck::xorshift(rng);
}
float uniform(float lo, float hi) {
    return lo + (hi - lo) * static_cast<float>(next() >> 8) / 16777216.0f;
}
} // namespace

int main() {
    UBRR0 = 0;
    UCSR0B = 1 << TXEN0;
    uint32_t bad = 0, products = 0;
    // the primitives: random operands and the edges
    for (uint32_t i = 0; i < 60000; ++i) {
        uint32_t a = next() & 0xFFFFFFul;
        if (i < 8)
            a = i < 4 ? i : 0xFFFFFFul - (i - 4);
        if (fik::sqQ16(a) != static_cast<uint32_t>((static_cast<uint64_t>(a) * a) >> 16))
            ++bad;
        int32_t x = static_cast<int32_t>(next());
        uint16_t b = static_cast<uint16_t>(next());
        if (i < 8) {
            x = (i & 1) ? INT32_MIN : INT32_MAX;
            b = (i & 2) ? 0xFFFF : 1;
        }
        const int64_t p = static_cast<int64_t>(x) * b;
        if (fik::mulQ16(x, b) != static_cast<int32_t>(p >> 16))
            ++bad;
        products += 2;
    }
    str("primitives ");
    num(products);
    str(" mismatches ");
    num(bad);
    str("\n");
    // columnDrop along moves (the prototype's column A)
    fik::Column k;
    fik::setColumn(k, 0.0f, 150.0f, 520.0f, 230.0f, 10000.0f / 163.0f * 4096.0f);
    uint32_t samples = 0, fixedSamples = 0, dropBad = 0;
    for (uint16_t m = 0; m < 150; ++m) {
        const float ax = uniform(-100, 100), ay = uniform(-100, 100), az = uniform(20, 280);
        const float bx = uniform(-100, 100), by = uniform(-100, 100), bz = uniform(20, 280);
        const float len = sqrtf((bx - ax) * (bx - ax) + (by - ay) * (by - ay) + (bz - az) * (bz - az));
        const float v = uniform(0.5f, 40.0f) * 0.008f; // mm per sample
        fik::State s1, s2;
        bool hist = false;
        for (float sMm = 0; sMm < len; sMm += v) {
            const float f = sMm / len;
            const float c[3] = {ax + (bx - ax) * f, ay + (by - ay) * f, az + (bz - az) * f};
            int32_t p[3];
            for (int i = 0; i < 3; ++i)
                fik::toQ16(c[i], p[i]);
            const float dx = c[0], dy = c[1] - 150.0f;
            const float radicand = 230.0f * 230.0f - (dx * dx + dy * dy);
            if (radicand < 3600.0f)
                break;
            ++samples;
            if (hist) {
                int32_t q1 = 0, q2 = 0;
                const bool ok1 = fik::columnDrop(k, s1, p, q1);
                const bool ok2 = refColumnDrop(&k, &s2, p, &q2);
                if (ok1 != ok2 || q1 != q2 || memcmp(&s1, &s2, sizeof s1) != 0)
                    ++dropBad;
                if (ok1) {
                    ++fixedSamples;
                    continue;
                }
            }
            hist = fik::seed(s1, sqrtf(radicand));
            memcpy(&s2, &s1, sizeof s1);
        }
    }
    str("columnDrop samples ");
    num(samples);
    str(" fixed ");
    num(fixedSamples);
    str(" mismatches ");
    num(dropBad);
    str("\n");
    str(bad == 0 && dropBad == 0 && fixedSamples > samples / 2 ? "PASS\n" : "FAIL\n");
    asm volatile("cli");
    asm volatile("sleep");
    for (;;) {
    }
}
