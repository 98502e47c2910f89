// The frame a board stores settings in (EEPROM, flash page): magic, length and a Fletcher-16 check around the core's
// bytes.
//
// The core hands the boards an opaque block; the frame lets a board say "nothing valid is
// stored" (blank EEPROM reads 0xFF, an erased flash page too, a different length means another
// firmware version's layout) without knowing what the bytes mean.
#pragma once

#include <stddef.h>
#include <stdint.h>

namespace delta {
namespace fw {
namespace board {

struct SettingsHeader {
    uint16_t magic;    // kSettingsMagic
    uint16_t length;   // payload bytes that follow
    uint16_t check;    // fletcher16(payload)
    uint16_t reserved; // 0; keeps the payload 4-byte aligned for flash pages
};

constexpr uint16_t kSettingsMagic = 0xD17A;

// Fletcher-16 (J. G. Fletcher, "An Arithmetic Checksum for Serial Transmissions", IEEE Trans.
// Commun. 1982), modulo 255.
inline uint16_t fletcher16(const uint8_t* data, size_t length) {
    uint16_t a = 0, b = 0;
    for (size_t i = 0; i < length; ++i) {
        a = static_cast<uint16_t>((a + data[i]) % 255);
        b = static_cast<uint16_t>((b + a) % 255);
    }
    return static_cast<uint16_t>((b << 8) | a);
}

inline SettingsHeader makeSettingsHeader(const uint8_t* data, size_t length) {
    SettingsHeader h;
    h.magic = kSettingsMagic;
    h.length = static_cast<uint16_t>(length);
    h.check = fletcher16(data, length);
    h.reserved = 0;
    return h;
}

inline bool settingsHeaderMatches(const SettingsHeader& h, const uint8_t* data, size_t length) {
    return h.magic == kSettingsMagic && h.length == length && h.check == fletcher16(data, length);
}

} // namespace board
} // namespace fw
} // namespace delta
