// Number formatting for the wire protocol (no printf: the AVR has no float printf), and the command-line words.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "core/portable/gcode_words.h"

namespace delta {
namespace fw {

// Writes v in decimal into buf (at least 12 bytes); returns the length (no terminator written).
size_t formatInteger(char* buf, int32_t v);

// Writes v with exactly `decimals` (0..4) digits after the point, rounded half away from zero;
// non-finite values are written as "nan"/"inf". buf needs 16 bytes. Returns the length.
size_t formatFixed(char* buf, float v, uint8_t decimals);

// Four upper-case hex digits.
void formatHex16(char* buf, uint16_t v);

// The command-line words and their parser are shared with the host's job check.
using portable::ParseError;
using portable::parseErrorText;
using portable::parseInteger;
using portable::parseNumber;
using portable::ParseResult;
using portable::parseWords;
using portable::Words;

} // namespace fw
} // namespace delta
