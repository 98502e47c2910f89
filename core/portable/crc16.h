// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, xorout 0) for the strong line framing; shared by host
// and firmware.
//
// Header-only, C++14 (Debian's avr-gcc 5.4), no library beyond <stdint.h>/<stddef.h>.
// Check value: crc16Ccitt("123456789") == 0x29B1.
#pragma once

#include <stddef.h>
#include <stdint.h>

namespace delta {
namespace portable {

constexpr uint16_t kCrc16Init = 0xFFFF;

// Feeds one byte into a running CRC (bitwise: no table, so it costs no RAM or flash on the AVR).
inline uint16_t crc16Update(uint16_t crc, uint8_t byte) {
    crc = static_cast<uint16_t>(crc ^ (static_cast<uint16_t>(byte) << 8));
    for (int bit = 0; bit < 8; ++bit)
        crc = (crc & 0x8000u) ? static_cast<uint16_t>((crc << 1) ^ 0x1021u) : static_cast<uint16_t>(crc << 1);
    return crc;
}

inline uint16_t crc16Ccitt(const uint8_t* data, size_t length, uint16_t crc = kCrc16Init) {
    for (size_t i = 0; i < length; ++i)
        crc = crc16Update(crc, data[i]);
    return crc;
}

inline uint16_t crc16Ccitt(const char* text, size_t length, uint16_t crc = kCrc16Init) {
    return crc16Ccitt(reinterpret_cast<const uint8_t*>(text), length, crc);
}

// Marlin's line checksum: XOR of every byte before '*'.
inline uint8_t xorChecksum(const char* text, size_t length) {
    uint8_t sum = 0;
    for (size_t i = 0; i < length; ++i)
        sum = static_cast<uint8_t>(sum ^ static_cast<uint8_t>(text[i]));
    return sum;
}

} // namespace portable
} // namespace delta
