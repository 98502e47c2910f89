// Number parsing and formatting for the wire protocol (no printf/strtod: the AVR has no float printf).
#pragma once

#include <stddef.h>
#include <stdint.h>

namespace delta { namespace fw {

// Parses [+-]digits[.digits] (at least one digit) at p; advances p past it. No exponent, no inf/nan.
bool parseNumber(const char*& p, float& out);

// Parses [+-]digits into a 32-bit integer; false on no digits or overflow.
bool parseInteger(const char*& p, int32_t& out);

// Writes v in decimal into buf (at least 12 bytes); returns the length (no terminator written).
size_t formatInteger(char* buf, int32_t v);

// Writes v with exactly `decimals` (0..4) digits after the point, rounded half away from zero;
// non-finite values are written as "nan"/"inf". buf needs 16 bytes. Returns the length.
size_t formatFixed(char* buf, float v, uint8_t decimals);

// Four upper-case hex digits.
void formatHex16(char* buf, uint16_t v);

// Parsed G-code words of one command line: the command (G or M and its number) and the
// parameters, one per letter. Column selectors "CA"/"CB"/"CC" are stored as C 0/1/2.
struct Words {
    char letter = 0;          // 'G' or 'M' (upper case)
    int32_t code = -1;        // the command number
    uint32_t present = 0;     // bit (letter - 'A') set when the parameter appeared
    uint32_t hasValue = 0;    // ... and carried a number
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

// Parses a command line (no N prefix, no checksum, no comment). Letters are case-insensitive;
// spaces between words optional.
ParseResult parseWords(const char* text, Words& words);

const char* parseErrorText(ParseError e);

} } // namespace delta::fw
