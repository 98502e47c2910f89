// Number parsing/formatting and G-code word splitting for the firmware's command lines.
#include "firmware/core/text.h"

#include <math.h>

namespace delta { namespace fw {

namespace {
bool isDigit(char c) { return c >= '0' && c <= '9'; }
char upper(char c) { return (c >= 'a' && c <= 'z') ? static_cast<char>(c - 'a' + 'A') : c; }
bool isSpace(char c) { return c == ' ' || c == '\t'; }
} // namespace

bool parseNumber(const char*& p, float& out) {
    const char* s = p;
    bool negative = false;
    if (*s == '+' || *s == '-')
        negative = *s++ == '-';
    // Integer and fraction as integers (up to 9 significant digits each) keep the conversion exact
    // for the values a sender writes (e.g. 0.001).
    uint32_t whole = 0, frac = 0, fracScale = 1;
    int digits = 0;
    while (isDigit(*s)) {
        if (whole > 99999999u)
            return false;
        whole = whole * 10u + static_cast<uint32_t>(*s - '0');
        ++s;
        ++digits;
    }
    if (*s == '.') {
        ++s;
        while (isDigit(*s)) {
            if (fracScale < 100000000u) {
                frac = frac * 10u + static_cast<uint32_t>(*s - '0');
                fracScale *= 10u;
            }
            ++s;
            ++digits;
        }
    }
    if (digits == 0)
        return false;
    float v = static_cast<float>(whole) + static_cast<float>(frac) / static_cast<float>(fracScale);
    out = negative ? -v : v;
    p = s;
    return true;
}

bool parseInteger(const char*& p, int32_t& out) {
    const char* s = p;
    bool negative = false;
    if (*s == '+' || *s == '-')
        negative = *s++ == '-';
    if (!isDigit(*s))
        return false;
    int32_t v = 0;
    while (isDigit(*s)) {
        if (v > 214748363)
            return false;
        v = v * 10 + (*s - '0');
        ++s;
    }
    out = negative ? -v : v;
    p = s;
    return true;
}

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
        len = 0;  // no "-0.00"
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

ParseResult parseWords(const char* text, Words& words) {
    words = Words();
    ParseResult result;
    const char* p = text;
    while (isSpace(*p))
        ++p;
    if (*p == 0) {
        result.error = ParseError::Empty;
        return result;
    }
    const char command = upper(*p);
    if (command != 'G' && command != 'M') {
        result.error = ParseError::NoCommand;
        result.letter = command;
        return result;
    }
    ++p;
    int32_t code = 0;
    if (!parseInteger(p, code) || code < 0) {
        result.error = ParseError::BadCommandNumber;
        result.letter = command;
        return result;
    }
    words.letter = command;
    words.code = code;
    while (true) {
        while (isSpace(*p))
            ++p;
        if (*p == 0)
            break;
        const char l = upper(*p);
        if (l < 'A' || l > 'Z') {
            result.error = ParseError::BadCharacter;
            result.letter = *p;
            return result;
        }
        ++p;
        const uint32_t bit = static_cast<uint32_t>(1) << (l - 'A');  // 1u is 16-bit on the AVR
        if (words.present & bit) {
            result.error = ParseError::RepeatedWord;
            result.letter = l;
            return result;
        }
        words.present |= bit;
        // Column selectors written with a letter: CA, CB, CC.
        const char next = upper(*p);
        if (l == 'C' && next >= 'A' && next <= 'C' && !isDigit(p[1]) && p[1] != '.' && p[1] != '-') {
            words.value['C' - 'A'] = static_cast<float>(next - 'A');
            words.hasValue |= bit;
            ++p;
            continue;
        }
        if (isDigit(*p) || *p == '-' || *p == '+' || *p == '.') {
            float v = 0;
            if (!parseNumber(p, v)) {
                result.error = ParseError::BadNumber;
                result.letter = l;
                return result;
            }
            words.value[l - 'A'] = v;
            words.hasValue |= bit;
            if (isDigit(*p) || *p == '.') {  // e.g. "X1.2.3"
                result.error = ParseError::BadNumber;
                result.letter = l;
                return result;
            }
        }
    }
    return result;
}

const char* parseErrorText(ParseError e) {
    switch (e) {
    case ParseError::None: return "ok";
    case ParseError::Empty: return "empty line";
    case ParseError::NoCommand: return "no G or M command";
    case ParseError::BadCommandNumber: return "bad command number";
    case ParseError::BadNumber: return "bad number";
    case ParseError::RepeatedWord: return "repeated word";
    case ParseError::BadCharacter: return "bad character";
    }
    return "?";
}

} } // namespace delta::fw
