// Register-level Hal of the Arduino Due: PIO, TC quadrature decoders, PWM, UART transmit ring, flash-page settings,
// watchdog.
#include "firmware/boards/due/due_hal.h"

#include "firmware/boards/common/settings_frame.h"
#include "firmware/boards/due/pins.h"
#include "firmware/boards/due/sam3x8e.h"

#include <string.h>

namespace delta {
namespace fw {
namespace due {

using namespace sam;

volatile uint32_t g_milliseconds = 0;
volatile int32_t g_encoderCountC = 0;
volatile uint8_t g_encoderStateC = 0;
volatile uint8_t g_txBuffer[kTxSize];
volatile uint32_t g_txHead = 0;
volatile uint32_t g_txTail = 0;

namespace {

inline uint32_t primaskSaveDisable() {
    uint32_t primask;
    __asm__ volatile("mrs %0, primask\n cpsid i" : "=r"(primask)::"memory");
    return primask;
}
inline void primaskRestore(uint32_t primask) {
    __asm__ volatile("msr primask, %0" ::"r"(primask) : "memory");
}

// Peripheral B on the given PIO pins (ABSR bit = 1), PIO no longer drives them.
void peripheralB(uint32_t pio, uint32_t bits) {
    reg(pio + kPioAbsr) |= bits;
    reg(pio + kPioPdr) = bits;
}

void initQuadratureDecoder(uint32_t tcBlock) {
    // §36.6.14: channel 0 counts the position, clocked by XC0 = the decoder, TIOA as trigger.
    reg(tcBlock + kTcCmr) = kTcCmrTcclksXc0 | kTcCmrEtrgedgRising | kTcCmrAbetrg;
    reg(tcBlock + kTcBmr) = kTcBmrQden | kTcBmrPosen | kTcBmrFilter | tcBmrMaxfilt(1);
    reg(tcBlock + kTcCcr) = kTcCcrClken | kTcCcrSwtrg;
}

bool flashPageWrite(uint32_t address, const uint32_t* words) {
    volatile uint32_t* latch = reinterpret_cast<volatile uint32_t*>(address);
    for (uint32_t i = 0; i < kFlashPageBytes / 4; ++i)
        latch[i] = words[i];
    const uint32_t page = (address - kFlashBank1) / kFlashPageBytes;
    reg(kEefc1 + kEefcFcr) = kEefcFcrKey | (page << 8) | kEefcCmdEwp;
    uint32_t status;
    while (((status = reg(kEefc1 + kEefcFsr)) & kEefcFsrFrdy) == 0) {
    }
    return (status & (kEefcFsrFcmde | kEefcFsrFlocke)) == 0;
}

} // namespace

void DueHal::init() {
    static const uint32_t kClocked[] = {kIdPioA, kIdPioB, kIdPioC, kIdPioD, kIdUart,
                                        kIdTc0,  kIdTc1,  kIdTc6,  kIdTc7,  kIdPwm};
    for (uint32_t id : kClocked)
        enablePeripheralClock(id);

    // Direction pins: outputs, low (coast).
    reg(kPioC + kPioCodr) = kDirPioCBits;
    reg(kPioC + kPioOer) = kDirPioCBits;
    reg(kPioC + kPioPer) = kDirPioCBits;

    // Limit switches: inputs with pull-ups and the glitch filter.
    reg(kPioC + kPioOdr) = kSwitchPioCBits;
    reg(kPioC + kPioPuer) = kSwitchPioCBits;
    reg(kPioC + kPioIfer) = kSwitchPioCBits;
    reg(kPioC + kPioPer) = kSwitchPioCBits;

    // Encoders A and B: TC0 and TC2 quadrature decoders on their TIOA/TIOB pins.
    peripheralB(kPioB, kEncAPioBBits);
    peripheralB(kPioC, kEncBPioCBits);
    initQuadratureDecoder(kTc0);
    initQuadratureDecoder(kTc2);

    // Encoder C: PIOD change interrupts on both pins (any edge, the default mode).
    reg(kPioD + kPioOdr) = kEncCPioDA | kEncCPioDB;
    reg(kPioD + kPioPer) = kEncCPioDA | kEncCPioDB;
    const uint32_t d = reg(kPioD + kPioPdsr);
    g_encoderStateC = static_cast<uint8_t>(((d & kEncCPioDA) ? 2 : 0) | ((d & kEncCPioDB) ? 1 : 0));
    const uint32_t stale = reg(kPioD + kPioIsr); // clear changes seen before now
    (void)stale;
    reg(kPioD + kPioIer) = kEncCPioDA | kEncCPioDB;

    // PWM: motors MCK/32, period 255; servo on CLKA = MCK/42, period 40000. CPOL = 0 makes the
    // low output (PWML) high for the duty part of the period (§38.6.2.2).
    reg(kPwmDis) = 0xFF;
    reg(kPwmClk) = pwmClkA(kServoClkaDiv, 0);
    for (uint32_t c = 0; c < 3; ++c) {
        const uint32_t ch = kMotorPwmChannel[c];
        reg(pwmCmr(ch)) = kMotorCpre;
        reg(pwmCprd(ch)) = kMotorPeriod;
        reg(pwmCdty(ch)) = 0;
    }
    reg(pwmCmr(kServoPwmChannel)) = kPwmCmrCpreClka;
    reg(pwmCprd(kServoPwmChannel)) = kServoPeriod;
    reg(pwmCdty(kServoPwmChannel)) = 0;
    peripheralB(kPioC, kPwmPioCBits);
    reg(kPwmEna) = (1u << 4) | (1u << 5) | (1u << 6) | (1u << 7);

    // UART: 115200 8N1, receive interrupt; the transmit interrupt is enabled while the ring has data.
    reg(kPioA + kPioAbsr) &= ~kUartPioABits; // peripheral A
    reg(kPioA + kPioPdr) = kUartPioABits;
    reg(kPioA + kPioPuer) = 1u << 8; // RX idles high with the 16U2 unplugged
    reg(kUartCr) = kUartCrRstrx | kUartCrRsttx | kUartCrRststa;
    reg(kUartMr) = kUartMrParNo;
    reg(kUartBrgr) = kUartCd;
    reg(kUartIer) = kUartSrRxrdy;
    reg(kUartCr) = kUartCrRxen | kUartCrTxen;

    // Priorities: serial and encoder C preempt the control tick, which is the lowest.
    nvicPriority(kIdUart, 2);
    nvicPriority(kIdPioD, 1);
    nvicEnable(kIdUart);
    nvicEnable(kIdPioD);
    reg(kScbShpr3) = (reg(kScbShpr3) & 0x00FFFFFFu) | (0xF0u << 24);

    // Control tick: SysTick on the core clock, 1 kHz.
    reg(kSysTickLoad) = kMasterClockHz / 1000 - 1;
    reg(kSysTickVal) = 0;
    reg(kSysTickCtrl) = kSysTickCtrlEnable | kSysTickCtrlTickint | kSysTickCtrlClksource;
}

uint32_t DueHal::micros() {
    const uint32_t primask = primaskSaveDisable();
    uint32_t ms = g_milliseconds;
    const uint32_t val = reg(kSysTickVal);
    if ((reg(kScbIcsr) & kScbIcsrPendstset) && val > (kMasterClockHz / 2000))
        ms += 1;
    primaskRestore(primask);
    return ms * 1000u + (kMasterClockHz / 1000 - 1 - val) / (kMasterClockHz / 1000000);
}

void DueHal::setMotorDuty(uint8_t column, int16_t duty) {
    if (column >= 3)
        return;
    if (!motorsEnabled_)
        duty = 0;
    const uint32_t in1 = kDirIn1[column], in2 = kDirIn2[column];
    uint32_t magnitude = 0;
    if (duty > 0) {
        magnitude = duty > kMaxDuty ? kMaxDuty : static_cast<uint32_t>(duty);
        reg(kPioC + kPioCodr) = in2;
        reg(kPioC + kPioSodr) = in1;
    } else if (duty < 0) {
        magnitude = duty < -kMaxDuty ? kMaxDuty : static_cast<uint32_t>(-duty);
        reg(kPioC + kPioCodr) = in1;
        reg(kPioC + kPioSodr) = in2;
    } else {
        reg(kPioC + kPioCodr) = in1 | in2;
    }
    reg(pwmCdtyupd(kMotorPwmChannel[column])) = magnitude; // takes effect at the period's end
}

void DueHal::setMotorsEnabled(bool enabled) {
    motorsEnabled_ = enabled;
    if (!enabled) {
        for (uint32_t c = 0; c < 3; ++c)
            reg(pwmCdtyupd(kMotorPwmChannel[c])) = 0;
        reg(kPioC + kPioCodr) = kDirPioCBits;
    }
}

int32_t DueHal::encoderCount(uint8_t column) {
    switch (column) {
    case 0:
        return static_cast<int32_t>(reg(kTc0 + kTcCv));
    case 1:
        return static_cast<int32_t>(reg(kTc2 + kTcCv));
    case 2:
        return g_encoderCountC; // 32-bit load: atomic on the Cortex-M3
    default:
        return 0;
    }
}

bool DueHal::limitSwitchOpen(uint8_t column) {
    if (column >= 3)
        return true;
    return (reg(kPioC + kPioPdsr) & kSwitch[column]) != 0;
}

void DueHal::setServoPulseUs(uint8_t servo, uint16_t pulseUs) {
    if (servo != 0)
        return;
    uint32_t counts = static_cast<uint32_t>(pulseUs) * kServoCountsPerUs;
    if (counts > kServoPeriod)
        counts = kServoPeriod;
    reg(pwmCdtyupd(kServoPwmChannel)) = counts; // 0: the pin stays low, no pulses
}

size_t DueHal::serialWrite(const uint8_t* data, size_t length) {
    size_t taken = 0;
    uint32_t head = g_txHead;
    while (taken < length) {
        const uint32_t next = (head + 1) & (kTxSize - 1);
        if (next == g_txTail)
            break;
        g_txBuffer[head] = data[taken++];
        head = next;
    }
    g_txHead = head;
    if (taken > 0)
        reg(kUartIer) = kUartSrTxrdy;
    return taken;
}

size_t DueHal::serialTxFree() {
    return (g_txTail - g_txHead - 1) & (kTxSize - 1);
}

bool DueHal::loadSettings(uint8_t* data, size_t length) {
    if (length + sizeof(board::SettingsHeader) > kSettingsBytes)
        return false;
    board::SettingsHeader header;
    memcpy(&header, reinterpret_cast<const void*>(kSettingsAddress), sizeof header);
    memcpy(data, reinterpret_cast<const void*>(kSettingsAddress + sizeof header), length);
    return board::settingsHeaderMatches(header, data, length);
}

bool DueHal::storeSettings(const uint8_t* data, size_t length) {
    if (length + sizeof(board::SettingsHeader) > kSettingsBytes)
        return false;
    const board::SettingsHeader header = board::makeSettingsHeader(data, length);
    uint32_t page[kFlashPageBytes / 4];
    uint8_t* bytes = reinterpret_cast<uint8_t*>(page);
    const size_t total = sizeof header + length;
    for (size_t offset = 0; offset < total; offset += kFlashPageBytes) {
        memset(page, 0xFF, sizeof page);
        for (size_t i = 0; i < kFlashPageBytes && offset + i < total; ++i) {
            const size_t at = offset + i;
            bytes[i] = at < sizeof header ? reinterpret_cast<const uint8_t*>(&header)[at] : data[at - sizeof header];
        }
        watchdogKick();
        if (!flashPageWrite(kSettingsAddress + offset, page))
            return false;
    }
    board::SettingsHeader check;
    memcpy(&check, reinterpret_cast<const void*>(kSettingsAddress), sizeof check);
    return memcmp(&check, &header, sizeof header) == 0;
}

void DueHal::watchdogKick() {
    reg(kWdtCr) = kWdtCrKey | kWdtCrWdrstt;
}

void DueHal::enterCritical() {
    savedPrimask_ = primaskSaveDisable();
}

void DueHal::exitCritical() {
    primaskRestore(savedPrimask_);
}

} // namespace due
} // namespace fw
} // namespace delta
