// Arduino Mega 2560 pin map and timer allocation of the delta robot (docs/boards.md has the wiring table).
//
// Timers (the thesis' Mega failed when the Arduino Servo library took over timers that the
// motor PWM needed, §7; here each timer has one owner and no library touches them):
//   Timer1 (16-bit)  servo pulses in hardware: fast PWM, TOP = ICR1 = 39999, clk/8 → 20 ms frame,
//                    0.5 µs resolution, OC1A = D11 (servo 0), OC1B = D12 (servo 1)
//   Timer3 (16-bit)  control tick: CTC, OCR3A = 2e6 / Hal::kControlRateHz − 1 at clk/8 (1999 for
//                    1 kHz, 3999 for the 500 Hz the Mega builds with); TCNT3 also gives micros()
//   Timer4 (16-bit)  motor PWM: fast PWM 8-bit, clk/8 → 7.8 kHz, OC4A/B/C = D6/D7/D8
//   Timer0, Timer2, Timer5: unused (free for later work)
// External interrupts INT0–INT5 take the six encoder channels, both edges each (×4 decoding).
#pragma once

#include "firmware/hal/hal.h"

#include <avr/io.h>
#include <stdint.h>

namespace delta {
namespace fw {
namespace mega {

// Encoders: channel A and B of each column on an external interrupt pin (any edge).
//   column A: A = D2  (PE4, INT4), B = D3  (PE5, INT5)
//   column B: A = D21 (PD0, INT0), B = D20 (PD1, INT1)
//   column C: A = D19 (PD2, INT2), B = D18 (PD3, INT3)
// D20/D21 carry the board's 10 kΩ I²C pull-ups, harmless for push-pull encoder outputs.
constexpr uint8_t kEncoderPortEBits = _BV(PE4) | _BV(PE5);
constexpr uint8_t kEncoderPortDBits = _BV(PD0) | _BV(PD1) | _BV(PD2) | _BV(PD3);

// L298N direction inputs on port A: IN1/IN2 of column A = D22/D23 (PA0/PA1), B = D24/D25
// (PA2/PA3), C = D26/D27 (PA4/PA5). IN1 high, IN2 low = positive duty = runner down.
constexpr uint8_t kDirIn1Bit[3] = {PA0, PA2, PA4};
constexpr uint8_t kDirIn2Bit[3] = {PA1, PA3, PA5};
constexpr uint8_t kDirPortABits = 0x3F;

// L298N enable inputs (ENA/ENB, jumper removed) = PWM: column A = D6 (PH3, OC4A),
// B = D7 (PH4, OC4B), C = D8 (PH5, OC4C).
constexpr uint8_t kPwmPortHBits = _BV(PH3) | _BV(PH4) | _BV(PH5);

// Top limit switches, NC to the pin, COM to ground, internal pull-up: closed (normal) reads 0,
// pressed or a broken wire reads 1. Column A = D30 (PC7), B = D31 (PC6), C = D32 (PC5).
constexpr uint8_t kSwitchBit[3] = {PC7, PC6, PC5};
constexpr uint8_t kSwitchPortCBits = _BV(PC7) | _BV(PC6) | _BV(PC5);

// Servo signal: servo 0 (gripper) = D11 (PB5, OC1A), servo 1 = D12 (PB6, OC1B).
constexpr uint8_t kServoPortBBits = _BV(PB5) | _BV(PB6);

// Serial: USART0 on D0/D1, the USB programming port (ATmega16U2), 115200 baud, U2X.
constexpr uint32_t kBaud = 115200;
constexpr uint16_t kUbrr = static_cast<uint16_t>((F_CPU / 8 + kBaud / 2) / kBaud - 1); // 16: +2.1 %

// Timer constants.
constexpr uint16_t kTickTop = static_cast<uint16_t>(F_CPU / 8 / Hal::kControlRateHz - 1);
constexpr uint16_t kUsPerTick = static_cast<uint16_t>(1000000UL / Hal::kControlRateHz);
constexpr uint16_t kServoTop = static_cast<uint16_t>(F_CPU / 8 / 50 - 1);       // 39999: 20 ms
constexpr uint8_t kServoTicksPerUs = static_cast<uint8_t>(F_CPU / 8 / 1000000); // 2

// Cycle probe for the emulator harness: the control tick writes 1 to GPIOR0 on entry and 0 on
// exit (one `out` each); firmware/boards/simavr times the writes in CPU cycles.
#define DELTA_MEGA_TICK_PROBE GPIOR0

} // namespace mega
} // namespace fw
} // namespace delta
