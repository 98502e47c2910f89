// Arduino Due pin map of the delta robot (docs/boards.md has the wiring table), with the SAM3X8E port bits behind each
// header pin.
//
// Peripherals: TC0 and TC2 in quadrature-decoder mode count columns A and B in hardware (the
// only two decoders whose TIOA/TIOB pins reach the Due's headers); column C uses PIO change
// interrupts on PIOD. PWM channels 4–6 drive the three L298N enables, channel 7 the servo.
// SysTick gives the 1 kHz control tick; UART (PA8/PA9) is the programming port.
#pragma once

#include "firmware/boards/due/sam3x8e.h"

#include <stdint.h>

namespace delta {
namespace fw {
namespace due {

// Encoders (peripheral B of the PIO for the TC inputs):
//   column A: A = D2  (PB25, TIOA0), B = D13 (PB27, TIOB0; the "L" LED's buffer input, harmless)
//   column B: A = D5  (PC25, TIOA6), B = D4  (PC26, TIOB6; D4 also ties to PA29, left an input)
//   column C: A = D25 (PD0), B = D26 (PD1), PIO change interrupts, ×4 in software
constexpr uint32_t kEncAPioBBits = (1u << 25) | (1u << 27);
constexpr uint32_t kEncBPioCBits = (1u << 25) | (1u << 26);
constexpr uint32_t kEncCPioDA = 1u << 0, kEncCPioDB = 1u << 1;

// L298N direction inputs on PIOC: column A IN1/IN2 = D33/D34 (PC1/PC2), B = D35/D36 (PC3/PC4),
// C = D37/D38 (PC5/PC6). IN1 high, IN2 low = positive duty = runner down.
constexpr uint32_t kDirIn1[3] = {1u << 1, 1u << 3, 1u << 5};
constexpr uint32_t kDirIn2[3] = {1u << 2, 1u << 4, 1u << 6};
constexpr uint32_t kDirPioCBits = 0x7Eu;

// L298N enables = PWM low outputs (peripheral B): column A = D9 (PC21, PWML4), B = D8
// (PC22, PWML5), C = D7 (PC23, PWML6). Servo 0 = D6 (PC24, PWML7).
constexpr uint32_t kMotorPwmChannel[3] = {4, 5, 6};
constexpr uint32_t kServoPwmChannel = 7;
constexpr uint32_t kPwmPioCBits = (1u << 21) | (1u << 22) | (1u << 23) | (1u << 24);

// Top limit switches on PIOC, NC to the pin, COM to ground, internal pull-up (1 = open =
// pressed or broken wire): column A = D47 (PC16), B = D48 (PC15), C = D49 (PC14).
constexpr uint32_t kSwitch[3] = {1u << 16, 1u << 15, 1u << 14};
constexpr uint32_t kSwitchPioCBits = (1u << 16) | (1u << 15) | (1u << 14);

// UART: URXD = D0 (PA8), UTXD = D1 (PA9), peripheral A; 115200 baud (CD 46: −0.9 %).
constexpr uint32_t kUartPioABits = (1u << 8) | (1u << 9);
constexpr uint32_t kBaud = 115200;
constexpr uint32_t kUartCd = (sam::kMasterClockHz / 16 + kBaud / 2) / kBaud;

// PWM clocks: motors at MCK/32 with period 255 → 10.3 kHz, duty in counts = |duty|;
// servo on CLKA = MCK/42 = 2 MHz with period 40000 → 20 ms, 0.5 µs per count.
constexpr uint32_t kMotorCpre = 5; // MCK / 2^5
constexpr uint32_t kMotorPeriod = 255;
constexpr uint32_t kServoClkaDiv = 42;
constexpr uint32_t kServoPeriod = 40000;
constexpr uint32_t kServoCountsPerUs = 2;

// Settings: the last 1 KiB of flash (bank 1, pages 1020–1023), kept out of the program by the
// linker script.
constexpr uint32_t kSettingsAddress = 0x000FFC00;
constexpr uint32_t kSettingsBytes = 1024;

} // namespace due
} // namespace fw
} // namespace delta
