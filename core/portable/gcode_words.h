// G-code words of one command line as the firmware reads them: the command, its parameters, why a line does not parse.
//
// Header-only, C++14 (Debian's avr-gcc 5.4), no heap: the firmware's parser (firmware/core), and the
// host's job check (device/job_streamer.cpp) reads each line with it before sending, so that both
// read the same words (docs/protocol.md, Host → firmware framing: "Words").
#pragma once

#include <stdint.h>

namespace delta {
namespace portable {

namespace words_detail {
inline bool isDigit(char c) {
    return c >= '0' && c <= '9';
}
inline char upper(char c) {
    return (c >= 'a' && c <= 'z') ? static_cast<char>(c - 'a' + 'A') : c;
}
inline bool isSpace(char c) {
    return c == ' ' || c == '\t';
}
} // namespace words_detail

// Parsed G-code words of one command line: the command (G or M and its number) and the
// parameters, one per letter. Column selectors "CA"/"CB"/"CC" are stored as C 0/1/2.
struct Words {
    char letter = 0;       // 'G' or 'M' (upper case)
    int32_t code = -1;     // the command number
    uint32_t present = 0;  // bit (letter - 'A') set when the parameter appeared
    uint32_t hasValue = 0; // ... and carried a number
    float value[26] = {};

    bool has(char l) const { return (present >> (l - 'A')) & 1u; }
    bool hasNumber(char l) const { return (hasValue >> (l - 'A')) & 1u; }
    float get(char l, float fallback = 0) const { return hasNumber(l) ? value[l - 'A'] : fallback; }
};

// Why a command line did not parse; `letter` says which word.
enum class ParseError : uint8_t { None = 0, Empty, NoCommand, BadCommandNumber, BadNumber, RepeatedWord, BadCharacter };

struct ParseResult {
    ParseError error = ParseError::None;
    char letter = 0;
};

// Parses [+-]digits[.digits] (at least one digit) at p; advances p past it. No exponent, no inf/nan.
inline bool parseNumber(const char*& p, float& out) {
    const char* s = p;
    bool negative = false;
    if (*s == '+' || *s == '-')
        negative = *s++ == '-';
    // Integer and fraction as integers (up to 9 significant digits each) keep the conversion exact
    // for the values a sender writes (e.g. 0.001).
    uint32_t whole = 0, frac = 0, fracScale = 1;
    int digits = 0;
    while (words_detail::isDigit(*s)) {
        if (whole > 99999999u)
            return false;
        whole = whole * 10u + static_cast<uint32_t>(*s - '0');
        ++s;
        ++digits;
    }
    if (*s == '.') {
        ++s;
        while (words_detail::isDigit(*s)) {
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

// Parses [+-]digits into a 32-bit integer; false on no digits or overflow.
inline bool parseInteger(const char*& p, int32_t& out) {
    const char* s = p;
    bool negative = false;
    if (*s == '+' || *s == '-')
        negative = *s++ == '-';
    if (!words_detail::isDigit(*s))
        return false;
    int32_t v = 0;
    while (words_detail::isDigit(*s)) {
        if (v > 214748363)
            return false;
        v = v * 10 + (*s - '0');
        ++s;
    }
    out = negative ? -v : v;
    p = s;
    return true;
}

// Parses a command line (no N prefix, no checksum, no comment). Letters are case-insensitive;
// spaces between words optional.
inline ParseResult parseWords(const char* text, Words& words) {
    words = Words();
    ParseResult result;
    const char* p = text;
    while (words_detail::isSpace(*p))
        ++p;
    if (*p == 0) {
        result.error = ParseError::Empty;
        return result;
    }
    const char command = words_detail::upper(*p);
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
        while (words_detail::isSpace(*p))
            ++p;
        if (*p == 0)
            break;
        const char l = words_detail::upper(*p);
        if (l < 'A' || l > 'Z') {
            result.error = ParseError::BadCharacter;
            result.letter = *p;
            return result;
        }
        ++p;
        const uint32_t bit = static_cast<uint32_t>(1) << (l - 'A'); // 1u is 16-bit on the AVR
        if (words.present & bit) {
            result.error = ParseError::RepeatedWord;
            result.letter = l;
            return result;
        }
        words.present |= bit;
        // Column selectors written with a letter: CA, CB, CC.
        const char next = words_detail::upper(*p);
        if (l == 'C' && next >= 'A' && next <= 'C' && !words_detail::isDigit(p[1]) && p[1] != '.' && p[1] != '-') {
            words.value['C' - 'A'] = static_cast<float>(next - 'A');
            words.hasValue |= bit;
            ++p;
            continue;
        }
        if (words_detail::isDigit(*p) || *p == '-' || *p == '+' || *p == '.') {
            float v = 0;
            if (!parseNumber(p, v)) {
                result.error = ParseError::BadNumber;
                result.letter = l;
                return result;
            }
            words.value[l - 'A'] = v;
            words.hasValue |= bit;
            if (words_detail::isDigit(*p) || *p == '.') { // e.g. "X1.2.3"
                result.error = ParseError::BadNumber;
                result.letter = l;
                return result;
            }
        }
    }
    return result;
}

inline const char* parseErrorText(ParseError e) {
    switch (e) {
    case ParseError::None:
        return "ok";
    case ParseError::Empty:
        return "empty line";
    case ParseError::NoCommand:
        return "no G or M command";
    case ParseError::BadCommandNumber:
        return "bad command number";
    case ParseError::BadNumber:
        return "bad number";
    case ParseError::RepeatedWord:
        return "repeated word";
    case ParseError::BadCharacter:
        return "bad character";
    }
    return "?";
}

} // namespace portable
} // namespace delta
