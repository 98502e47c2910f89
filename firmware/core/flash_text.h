// Reply texts kept in program memory on the AVR (avr-gcc copies every other string literal into its 8 KiB of SRAM).
//
// DELTA_FW_FLASH("text") gives a const FlashText*; Output::str() has an overload that reads it
// with pgm_read_byte on the AVR. On the other boards and the host it is the literal itself.
#pragma once

#if defined(__AVR__)
#include <avr/pgmspace.h>
#endif

namespace delta {
namespace fw {

struct FlashText; // never defined: only pointers to it, into program memory on the AVR

// A named constant array in program memory (read it through a FlashText pointer).
#if defined(__AVR__)
#define DELTA_FW_FLASH_ARRAY PROGMEM
#else
#define DELTA_FW_FLASH_ARRAY
#endif

#if defined(__AVR__)
#define DELTA_FW_FLASH(s) (reinterpret_cast<const ::delta::fw::FlashText*>(PSTR(s)))
inline char flashChar(const FlashText* s, unsigned i) {
    return static_cast<char>(pgm_read_byte(reinterpret_cast<const char*>(s) + i));
}
#else
#define DELTA_FW_FLASH(s) (reinterpret_cast<const ::delta::fw::FlashText*>(s))
inline char flashChar(const FlashText* s, unsigned i) {
    return reinterpret_cast<const char*>(s)[i];
}
#endif

} // namespace fw
} // namespace delta
