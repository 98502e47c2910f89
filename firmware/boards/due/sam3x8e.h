// The SAM3X8E registers this firmware uses, written from the Atmel SAM3X/A datasheet (doc11057, rev. 2015): addresses,
// offsets and bits.
//
// Only what boards/due touches: PMC, EEFC, PIO, UART, TC (quadrature decoder), PWM, WDT, and
// the Cortex-M3 core's SysTick, NVIC, SCB and DWT. Section numbers refer to the datasheet.
#pragma once

#include <stdint.h>

namespace delta {
namespace fw {
namespace sam {

inline volatile uint32_t& reg(uint32_t address) {
    return *reinterpret_cast<volatile uint32_t*>(address);
}

// Peripheral identifiers (§9.1): bit in PMC_PCER0 (< 32) or PMC_PCER1 (≥ 32), NVIC IRQ number.
constexpr uint32_t kIdUart = 8;
constexpr uint32_t kIdPioA = 11, kIdPioB = 12, kIdPioC = 13, kIdPioD = 14;
constexpr uint32_t kIdTc0 = 27; // TC0 block, channel 0
constexpr uint32_t kIdTc1 = 28; // TC0 block, channel 1 (QDEC revolution counter)
constexpr uint32_t kIdTc6 = 33; // TC2 block, channel 0
constexpr uint32_t kIdTc7 = 34; // TC2 block, channel 1
constexpr uint32_t kIdPwm = 36;
constexpr uint32_t kIrqCount = 45;

// Power management controller (§28.15).
constexpr uint32_t kPmc = 0x400E0600;
constexpr uint32_t kPmcPcer0 = kPmc + 0x10, kPmcPcer1 = kPmc + 0x100;
constexpr uint32_t kCkgrMor = kPmc + 0x20, kCkgrPllar = kPmc + 0x28, kPmcMckr = kPmc + 0x30, kPmcSr = kPmc + 0x68;
constexpr uint32_t kCkgrMorKey = 0x37u << 16, kCkgrMorMoscxten = 1u << 0, kCkgrMorMoscrcen = 1u << 3;
constexpr uint32_t kCkgrMorMoscsel = 1u << 24;
inline constexpr uint32_t ckgrMorMoscxtst(uint32_t v) {
    return (v & 0xFF) << 8;
}
constexpr uint32_t kPmcSrMoscxts = 1u << 0, kPmcSrLocka = 1u << 1, kPmcSrMckrdy = 1u << 3, kPmcSrMoscsels = 1u << 16;
constexpr uint32_t kCkgrPllarOne = 1u << 29;
inline constexpr uint32_t ckgrPllar(uint32_t mul, uint32_t count, uint32_t div) {
    return kCkgrPllarOne | ((mul & 0x7FF) << 16) | ((count & 0x3F) << 8) | (div & 0xFF);
}
constexpr uint32_t kPmcMckrCssMask = 3u, kPmcMckrCssMain = 1u, kPmcMckrCssPlla = 2u;
constexpr uint32_t kPmcMckrPresMask = 7u << 4, kPmcMckrPresClk2 = 1u << 4;

inline void enablePeripheralClock(uint32_t id) {
    if (id < 32)
        reg(kPmcPcer0) = 1u << id;
    else
        reg(kPmcPcer1) = 1u << (id - 32);
}

// Enhanced embedded flash controllers, one per 256 KiB bank (§18.5).
constexpr uint32_t kEefc0 = 0x400E0A00, kEefc1 = 0x400E0C00;
constexpr uint32_t kEefcFmr = 0x00, kEefcFcr = 0x04, kEefcFsr = 0x08;
inline constexpr uint32_t eefcFmrFws(uint32_t waitStates) {
    return (waitStates & 0xF) << 8;
}
constexpr uint32_t kEefcFcrKey = 0x5Au << 24;
constexpr uint32_t kEefcCmdEwp = 0x03; // erase page and write page
constexpr uint32_t kEefcFsrFrdy = 1u << 0, kEefcFsrFcmde = 1u << 1, kEefcFsrFlocke = 1u << 2;
constexpr uint32_t kFlashBank1 = 0x000C0000, kFlashPageBytes = 256;

// Parallel I/O controllers (§31.7).
constexpr uint32_t kPioA = 0x400E0E00, kPioB = 0x400E1000, kPioC = 0x400E1200, kPioD = 0x400E1400;
constexpr uint32_t kPioPer = 0x00, kPioPdr = 0x04, kPioOer = 0x10, kPioOdr = 0x14, kPioIfer = 0x20;
constexpr uint32_t kPioSodr = 0x30, kPioCodr = 0x34, kPioPdsr = 0x3C, kPioIer = 0x40, kPioIdr = 0x44;
constexpr uint32_t kPioIsr = 0x4C, kPioPudr = 0x60, kPioPuer = 0x64, kPioAbsr = 0x70;

// UART, the programming port's serial line through the ATmega16U2 (§34.6).
constexpr uint32_t kUart = 0x400E0800;
constexpr uint32_t kUartCr = kUart + 0x00, kUartMr = kUart + 0x04, kUartIer = kUart + 0x08, kUartIdr = kUart + 0x0C;
constexpr uint32_t kUartSr = kUart + 0x14, kUartRhr = kUart + 0x18, kUartThr = kUart + 0x1C, kUartBrgr = kUart + 0x20;
constexpr uint32_t kUartCrRstrx = 1u << 2, kUartCrRsttx = 1u << 3, kUartCrRxen = 1u << 4, kUartCrTxen = 1u << 6;
constexpr uint32_t kUartCrRststa = 1u << 8;
constexpr uint32_t kUartMrParNo = 4u << 9;
constexpr uint32_t kUartSrRxrdy = 1u << 0, kUartSrTxrdy = 1u << 1, kUartSrOvre = 1u << 5, kUartSrFrame = 1u << 6;

// Timer counters: three blocks of three channels (§36.7). Channel n at block + 0x40·n.
constexpr uint32_t kTc0 = 0x40080000, kTc2 = 0x40088000;
constexpr uint32_t kTcCcr = 0x00, kTcCmr = 0x04, kTcCv = 0x10;
constexpr uint32_t kTcBmr = 0xC4;
constexpr uint32_t kTcCcrClken = 1u << 0, kTcCcrSwtrg = 1u << 2;
constexpr uint32_t kTcCmrTcclksXc0 = 5u, kTcCmrEtrgedgRising = 1u << 8, kTcCmrAbetrg = 1u << 10;
constexpr uint32_t kTcBmrQden = 1u << 8, kTcBmrPosen = 1u << 9, kTcBmrFilter = 1u << 19;
inline constexpr uint32_t tcBmrMaxfilt(uint32_t v) {
    return (v & 0x3F) << 20;
}

// Pulse width modulation controller (§38.7). Channel n at 0x200 + 0x20·n.
constexpr uint32_t kPwm = 0x40094000;
constexpr uint32_t kPwmClk = kPwm + 0x00, kPwmEna = kPwm + 0x04, kPwmDis = kPwm + 0x08;
inline constexpr uint32_t pwmCmr(uint32_t ch) {
    return kPwm + 0x200 + 0x20 * ch;
}
inline constexpr uint32_t pwmCdty(uint32_t ch) {
    return kPwm + 0x204 + 0x20 * ch;
}
inline constexpr uint32_t pwmCdtyupd(uint32_t ch) {
    return kPwm + 0x208 + 0x20 * ch;
}
inline constexpr uint32_t pwmCprd(uint32_t ch) {
    return kPwm + 0x20C + 0x20 * ch;
}
constexpr uint32_t kPwmCmrCpreClka = 11u, kPwmCmrCpol = 1u << 9;
inline constexpr uint32_t pwmClkA(uint32_t diva, uint32_t prea) {
    return (diva & 0xFF) | ((prea & 0xF) << 8);
}

// Watchdog (§15.5): WDT_MR can be written once after reset.
constexpr uint32_t kWdtCr = 0x400E1A50, kWdtMr = 0x400E1A54;
constexpr uint32_t kWdtCrKey = 0xA5u << 24, kWdtCrWdrstt = 1u;
inline constexpr uint32_t wdtMr(uint32_t wdv, uint32_t wdd) {
    return (wdv & 0xFFF) | ((wdd & 0xFFF) << 16);
}
constexpr uint32_t kWdtMrWdrsten = 1u << 13, kWdtMrWddis = 1u << 15, kWdtMrWddbghlt = 1u << 28,
                   kWdtMrWdidlehlt = 1u << 29;

// Cortex-M3 core (ARMv7-M Architecture Reference Manual, B3).
constexpr uint32_t kSysTickCtrl = 0xE000E010, kSysTickLoad = 0xE000E014, kSysTickVal = 0xE000E018;
constexpr uint32_t kSysTickCtrlEnable = 1u << 0, kSysTickCtrlTickint = 1u << 1, kSysTickCtrlClksource = 1u << 2;
constexpr uint32_t kNvicIser0 = 0xE000E100, kNvicIpr0 = 0xE000E400;
constexpr uint32_t kScbIcsr = 0xE000ED04, kScbVtor = 0xE000ED08, kScbShpr3 = 0xE000ED20;
constexpr uint32_t kScbIcsrPendstset = 1u << 26;
constexpr uint32_t kDemcr = 0xE000EDFC, kDemcrTrcena = 1u << 24;
constexpr uint32_t kDwtCtrl = 0xE0001000, kDwtCyccnt = 0xE0001004, kDwtCtrlCyccntena = 1u;

inline void nvicEnable(uint32_t irq) {
    reg(kNvicIser0 + 4 * (irq / 32)) = 1u << (irq % 32);
}
// SAM3X implements the top 4 bits of each priority byte: 0 (highest) .. 15 (lowest).
inline void nvicPriority(uint32_t irq, uint8_t priority) {
    *reinterpret_cast<volatile uint8_t*>(kNvicIpr0 + irq) = static_cast<uint8_t>(priority << 4);
}

constexpr uint32_t kMasterClockHz = 84000000;

} // namespace sam
} // namespace fw
} // namespace delta
