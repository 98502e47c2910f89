// Runs in simavr (tools/mega-pid-equivalence): Pid::update in assembly (pid.cpp on the AVR) against its C
// reference (pid_reference.cpp) on the same inputs; after every update the duty and the whole object
// (state and constants) must be identical. Prints the counts on UART0 and stops.
#include "avr_check_io.h"

#include <avr/io.h>
#include <stdint.h>
#include <string.h>

#include "firmware/core/pid.h"

extern "C" {
void refConfigure(float kp, float ki, float kd, float dtS, float filterHz, float outMax, float friction, float ff);
void refReset(int32_t input, float output);
void refShift(int32_t delta);
int16_t refUpdate(int32_t sp, int32_t input, int32_t vel);
const void* refState();
unsigned refSize();
}

namespace {
using avrcheck::num;
using avrcheck::put;
using avrcheck::str;
uint32_t rng = 0x12345678u;
uint32_t next() {
    return avrcheck::xorshift(rng);
}
float uniform(float lo, float hi) {
    return lo + (hi - lo) * static_cast<float>(next() >> 8) / 16777216.0f;
}
// a signed value spread over many magnitudes: 0, ±1, small, medium, large, and the 16-bit edges
int32_t spread() {
    const uint32_t r = next();
    const int32_t s = (r & 1) ? -1 : 1;
    switch ((r >> 1) & 15) {
    case 0:
        return 0;
    case 1:
        return s;
    case 2:
        return s * static_cast<int32_t>((r >> 8) & 0x3F);
    case 3:
        return s * static_cast<int32_t>((r >> 8) & 0x3FF);
    case 4:
        return s * static_cast<int32_t>((r >> 8) & 0x3FFF);
    case 5:
        return s * static_cast<int32_t>((r >> 8) & 0xFFFF);
    case 6:
        return s * static_cast<int32_t>((r >> 8) & 0xFFFFF);
    case 7:
        return s * static_cast<int32_t>(0x7FFF + ((r >> 8) & 3) - 1);
    case 8:
        return s * static_cast<int32_t>(0x8000 + ((r >> 8) & 3) - 1);
    case 9:
        return static_cast<int32_t>(next());
    default:
        return s * static_cast<int32_t>((r >> 8) & 0xFFF);
    }
}
} // namespace

int main() {
    UBRR0 = 0;
    UCSR0B = 1 << TXEN0;
    static delta::fw::Pid pid;
#ifndef PID_EQ_CONFIGS
#define PID_EQ_CONFIGS 400
#endif
    const uint16_t configs = PID_EQ_CONFIGS;
    const uint16_t perConfig = 4000;
    uint32_t updates = 0, mismatches = 0, narrowUpdates = 0;
    uint16_t narrowConfigs = 0;
    str("pid equivalence: object ");
    num(sizeof pid);
    str(" / ");
    num(refSize());
    str(" bytes\n");
    for (uint16_t c = 0; c < configs; ++c) {
        float kp, ki, kd, hz, fr, ff;
        if (c == 0) { // factory gains
            kp = 12;
            ki = 60;
            kd = 0.3f;
            hz = 30;
            fr = 30;
            ff = 0.3f;
        } else if (c == 1) { // the thesis' gains
            kp = 0.5f;
            ki = 0.001f;
            kd = 0.3f;
            hz = 30;
            fr = 0;
            ff = 0;
        } else if (next() & 3) { // gains on the 16-bit path (kp 0.3..16, ki ≤ 62, kd 0.035..0.6)
            kp = uniform(0.3f, 15.9f);
            ki = uniform(0, 1) < 0.2f ? 0.0f : uniform(0.0f, 62.0f);
            kd = uniform(0.035f, 0.6f);
            const float hzs[6] = {0.0f, 5.0f, 30.0f, 100.0f, 400.0f, 10000.0f};
            hz = hzs[next() % 6];
            fr = uniform(0, 1) < 0.4f ? 0.0f : uniform(0.0f, 60.0f);
            ff = uniform(0, 1) < 0.3f ? 0.0f : uniform(0.0f, 1.2f);
        } else {
            kp = uniform(0, 1) < 0.1f ? 0.0f : uniform(0.01f, 16.0f);
            ki = uniform(0, 1) < 0.2f ? 0.0f : uniform(0.0f, 120.0f);
            kd = uniform(0, 1) < 0.2f ? 0.0f : uniform(0.0f, 0.6f);
            const float hzs[6] = {0.0f, 5.0f, 30.0f, 100.0f, 400.0f, 10000.0f};
            hz = hzs[next() % 6];
            fr = uniform(0, 1) < 0.4f ? 0.0f : uniform(0.0f, 60.0f);
            ff = uniform(0, 1) < 0.3f ? 0.0f : uniform(0.0f, 1.2f);
        }
        pid.configure(kp, ki, kd, 0.001f, hz, 255.0f, fr, ff);
        refConfigure(kp, ki, kd, 0.001f, hz, 255.0f, fr, ff);
        const bool narrow = *reinterpret_cast<const uint8_t*>(&pid) != 0;
        narrowConfigs = static_cast<uint16_t>(narrowConfigs + (narrow ? 1 : 0));
        int32_t input = spread();
        const float out0 = uniform(-255.0f, 255.0f);
        pid.reset(input, out0);
        refReset(input, out0);
        uint32_t bad = 0;
        for (uint16_t k = 0; k < perConfig; ++k) {
            const uint32_t r = next();
            if ((r & 0xFF) == 0) {
                const int32_t d = spread();
                pid.shiftInput(d);
                refShift(d);
            }
            if ((r & 0x1FF) == 0x100) { // out of saturation again now and then (bumpless enable)
                const float o = uniform(-200.0f, 200.0f);
                pid.reset(input, o);
                refReset(input, o);
            }
            // the measurement: mostly small steps, sometimes a jump
            if (((r >> 8) & 31) == 1) // a step at the derivative's clamp (±1024)
                input += static_cast<int32_t>(1021 + next() % 8) * ((r & 0x100000) ? 1 : -1);
            else
                input += ((r >> 8) & 7) == 0 ? spread() : static_cast<int32_t>((r >> 11) & 7) - 3;
            int32_t sp = input * 4096 + spread() * (((r >> 14) & 1) ? 1 : 16) + static_cast<int32_t>((r >> 15) & 0xFFF);
            if (((r >> 27) & 15) == 0)
                sp = static_cast<int32_t>(next());
            if (((r >> 27) & 3) == 1 ||
                ((r >> 27) & 3) == 2) { // an error (1/16 count) at an edge: the friction band, the integral's clamp
                static const int32_t edges[] = {0, 1, 23, 24, 25, 26, 4095, 4096, 4097, 32766, 32767, 32768, 16, 400};
                const uint32_t q = next();
                int32_t eQ4 = edges[q % (sizeof edges / sizeof edges[0])] + static_cast<int32_t>((q >> 8) & 3) - 1;
                if (q & 0x10000)
                    eQ4 = -eQ4;
                sp = (input * 16 + eQ4) * 256 + static_cast<int32_t>((q >> 20) & 0xFF);
            }
            const int32_t vel = ((r >> 20) & 3) == 0 ? 0 : spread();
            const int16_t a = pid.update(sp, input, vel);
            const int16_t b = refUpdate(sp, input, vel);
            if (a != b || memcmp(&pid, refState(), sizeof pid) != 0) {
                if (mismatches + bad < 8) {
                    str("MISMATCH config ");
                    num(c);
                    str(" update ");
                    num(k);
                    str(" asm ");
                    num(static_cast<uint16_t>(a));
                    str(" c ");
                    num(static_cast<uint16_t>(b));
                    str("\n");
                }
                ++bad;
                memcpy(&pid, refState(), sizeof pid); // continue from the reference's state
            }
        }
        updates += perConfig;
        if (narrow)
            narrowUpdates += perConfig;
        mismatches += bad;
    }
    str("configs ");
    num(configs);
    str(" narrow ");
    num(narrowConfigs);
    str(" updates ");
    num(updates);
    str(" narrow-path updates ");
    num(narrowUpdates);
    str(" mismatches ");
    num(mismatches);
    str("\n");
    str(mismatches == 0 ? "PASS\n" : "FAIL\n");
    asm volatile("cli");
    asm volatile("sleep");
    for (;;) {
    }
}
