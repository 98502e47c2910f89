// For the simavr check programs in this folder: text out on USART0 (polled, no interrupts) and a
// seeded xorshift32 generator, so that each check prints its counts and draws the same inputs.
#pragma once

#include <avr/io.h>
#include <stdint.h>

namespace avrcheck {

inline void put(char c) {
    while (!(UCSR0A & (1 << UDRE0))) {
    }
    UDR0 = c;
}
inline void str(const char* s) {
    while (*s)
        put(*s++);
}
inline void num(uint32_t v) {
    char b[11];
    int n = 0;
    do {
        b[n++] = static_cast<char>('0' + v % 10);
        v /= 10;
    } while (v);
    while (n)
        put(b[--n]);
}
inline uint32_t xorshift(uint32_t& state) {
    state ^= state << 13;
    state ^= state >> 17;
    state ^= state << 5;
    return state;
}

} // namespace avrcheck
