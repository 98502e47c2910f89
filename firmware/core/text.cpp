// Number formatting for the firmware's replies (the parsing is core/portable/gcode_words.h).
#include "firmware/core/text.h"

#include <math.h>

namespace delta {
namespace fw {

size_t formatInteger(char* buf, int32_t v) {
    char tmp[11];
    size_t n = 0, len = 0;
    uint32_t u = v < 0 ? static_cast<uint32_t>(-(v + 1)) + 1u : static_cast<uint32_t>(v);
    do {
        tmp[n++] = static_cast<char>('0' + u % 10u);
        u /= 10u;
    } while (u != 0);
    if (v < 0)
        buf[len++] = '-';
    while (n > 0)
        buf[len++] = tmp[--n];
    return len;
}

size_t formatFixed(char* buf, float v, uint8_t decimals) {
    if (v != v) {
        buf[0] = 'n', buf[1] = 'a', buf[2] = 'n';
        return 3;
    }
    if (decimals > 4)
        decimals = 4;
    size_t len = 0;
    if (v < 0) {
        buf[len++] = '-';
        v = -v;
    }
    if (v > 2.0e9f) {
        buf[len++] = 'i', buf[len++] = 'n', buf[len++] = 'f';
        return len;
    }
    uint32_t scale = 1;
    for (uint8_t i = 0; i < decimals; ++i)
        scale *= 10u;
    // Split before scaling so large values keep their integer part exact.
    uint32_t whole = static_cast<uint32_t>(v);
    uint32_t frac = static_cast<uint32_t>((v - static_cast<float>(whole)) * static_cast<float>(scale) + 0.5f);
    if (frac >= scale) {
        frac -= scale;
        ++whole;
    }
    if (len == 1 && whole == 0 && frac == 0)
        len = 0; // no "-0.00"
    char tmp[11];
    size_t n = 0;
    do {
        tmp[n++] = static_cast<char>('0' + whole % 10u);
        whole /= 10u;
    } while (whole != 0);
    while (n > 0)
        buf[len++] = tmp[--n];
    if (decimals > 0) {
        buf[len++] = '.';
        for (uint8_t i = decimals; i > 0; --i) {
            buf[len + i - 1] = static_cast<char>('0' + frac % 10u);
            frac /= 10u;
        }
        len += decimals;
    }
    return len;
}

void formatHex16(char* buf, uint16_t v) {
    static const char kHex[] = "0123456789ABCDEF";
    for (int i = 3; i >= 0; --i) {
        buf[i] = kHex[v & 0xF];
        v = static_cast<uint16_t>(v >> 4);
    }
}

} // namespace fw
} // namespace delta
