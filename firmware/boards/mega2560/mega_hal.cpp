// Register-level Hal of the Arduino Mega 2560: timers, ports, USART0 transmit ring, EEPROM settings, watchdog.
#include "firmware/boards/mega2560/mega_hal.h"

#include "firmware/boards/common/settings_frame.h"
#include "firmware/boards/mega2560/pins.h"

#include <avr/eeprom.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>

namespace delta {
namespace fw {
namespace mega {

volatile uint32_t g_ticks = 0;
volatile int32_t g_encoderCount[3] = {0, 0, 0};
volatile uint8_t g_encoderState[3] = {0, 0, 0};
volatile uint8_t g_txBuffer[kTxSize];
volatile uint8_t g_txHead = 0;
volatile uint8_t g_txTail = 0;

namespace {
volatile uint8_t* const kPwmOcrLow[3] = {&OCR4AL, &OCR4BL, &OCR4CL};
const uint8_t kPwmCom[3] = {_BV(COM4A1), _BV(COM4B1), _BV(COM4C1)};
constexpr uint16_t kEepromHeaderAddress = 0;
constexpr uint16_t kEepromPayloadAddress = sizeof(board::SettingsHeader);
} // namespace

void MegaHal::init() {
    // Direction pins low (coast), outputs.
    PORTA &= static_cast<uint8_t>(~kDirPortABits);
    DDRA |= kDirPortABits;

    // Motor PWM, Timer4: fast PWM 8-bit (WGM4 = 5), clk/8 → 7.8 kHz, OC4A/B/C non-inverting
    // while the duty is not 0 (disconnected at 0: fast PWM would still pulse for one count).
    OCR4A = 0;
    OCR4B = 0;
    OCR4C = 0;
    PORTH &= static_cast<uint8_t>(~kPwmPortHBits);
    TCCR4A = _BV(WGM40);
    TCCR4B = _BV(WGM42) | _BV(CS41);
    DDRH |= kPwmPortHBits;

    // Servo pulses, Timer1: fast PWM with TOP = ICR1 (WGM1 = 14), clk/8; outputs connected when
    // a pulse width is first set.
    ICR1 = kServoTop;
    OCR1A = 0;
    OCR1B = 0;
    TCCR1A = _BV(WGM11);
    TCCR1B = _BV(WGM13) | _BV(WGM12) | _BV(CS11);
    PORTB &= static_cast<uint8_t>(~kServoPortBBits);
    DDRB |= kServoPortBBits;

    // Control tick, Timer3: CTC on OCR3A (WGM3 = 4), clk/8 → Hal::kControlRateHz.
    OCR3A = kTickTop;
    TCCR3A = 0;
    TCCR3B = _BV(WGM32) | _BV(CS31);
    TIMSK3 = _BV(OCIE3A);

    // Limit switches: inputs with pull-ups.
    DDRC &= static_cast<uint8_t>(~kSwitchPortCBits);
    PORTC |= kSwitchPortCBits;

    // Encoders: inputs (no pull-ups: push-pull outputs), INT0–INT5 on any edge.
    DDRD &= static_cast<uint8_t>(~kEncoderPortDBits);
    DDRE &= static_cast<uint8_t>(~kEncoderPortEBits);
    const uint8_t d = PIND, e = PINE;
    g_encoderState[0] = static_cast<uint8_t>(((e >> PE4) & 1) << 1 | ((e >> PE5) & 1));
    g_encoderState[1] = static_cast<uint8_t>(((d >> PD0) & 1) << 1 | ((d >> PD1) & 1));
    g_encoderState[2] = static_cast<uint8_t>(((d >> PD2) & 1) << 1 | ((d >> PD3) & 1));
    EICRA = _BV(ISC00) | _BV(ISC10) | _BV(ISC20) | _BV(ISC30);
    EICRB = _BV(ISC40) | _BV(ISC50);
    EIFR = 0x3F;
    EIMSK = 0x3F;

    // USART0: 115200 baud with U2X, 8N1, receiver and its interrupt on, transmitter on for good
    // (never switched off again: simavr, like some real parts, stops flagging UDRE after TXEN
    // is toggled). UDRIE0 is set when there is something to send.
    UBRR0 = kUbrr;
    UCSR0A = _BV(U2X0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);

    wdt_enable(WDTO_500MS);
}

uint32_t MegaHal::micros() {
    const uint8_t sreg = SREG;
    cli();
    uint32_t ticks = g_ticks;
    const uint16_t counts = TCNT3;
    if ((TIFR3 & _BV(OCF3A)) && counts < kTickTop / 2)
        ticks += 1; // a tick is pending, not yet counted
    SREG = sreg;
    return ticks * kUsPerTick + counts / kServoTicksPerUs;
}

void MegaHal::setMotorDuty(uint8_t column, int16_t duty) {
    if (column >= 3)
        return;
    if (!motorsEnabled_)
        duty = 0;
    const uint8_t in1 = _BV(kDirIn1Bit[column]), in2 = _BV(kDirIn2Bit[column]);
    uint8_t magnitude;
    if (duty > 0) {
        magnitude = duty > kMaxDuty ? static_cast<uint8_t>(kMaxDuty) : static_cast<uint8_t>(duty);
        PORTA = static_cast<uint8_t>((PORTA & ~in2) | in1);
    } else if (duty < 0) {
        magnitude = duty < -kMaxDuty ? static_cast<uint8_t>(kMaxDuty) : static_cast<uint8_t>(-duty);
        PORTA = static_cast<uint8_t>((PORTA & ~in1) | in2);
    } else {
        magnitude = 0;
        PORTA = static_cast<uint8_t>(PORTA & ~(in1 | in2));
    }
    *kPwmOcrLow[column] = magnitude; // 8-bit PWM: the high byte stays 0
    const uint8_t sreg = SREG;       // TCCR4A is shared by the three columns
    cli();
    TCCR4A = magnitude != 0 ? static_cast<uint8_t>(TCCR4A | kPwmCom[column])
                            : static_cast<uint8_t>(TCCR4A & ~kPwmCom[column]);
    SREG = sreg;
}

void MegaHal::setMotorsEnabled(bool enabled) {
    const uint8_t sreg = SREG;
    cli();
    motorsEnabled_ = enabled;
    if (!enabled) {
        OCR4A = 0;
        OCR4B = 0;
        OCR4C = 0;
        TCCR4A = _BV(WGM40);
        PORTA &= static_cast<uint8_t>(~kDirPortABits);
    }
    SREG = sreg;
}

int32_t MegaHal::encoderCount(uint8_t column) {
    if (column >= 3)
        return 0;
    const uint8_t sreg = SREG;
    cli();
    const int32_t count = g_encoderCount[column];
    SREG = sreg;
    return count;
}

bool MegaHal::limitSwitchOpen(uint8_t column) {
    if (column >= 3)
        return true;
    return (PINC & _BV(kSwitchBit[column])) != 0;
}

// The control tick's reads: the three counts in one critical section (12 bytes copied), the three
// switches (PC7, PC6, PC5 for columns A, B, C) from one PINC read.
void MegaHal::readColumns(int32_t count[3], uint8_t& switchesOpen) {
    static_assert(kSwitchBit[0] == PC7 && kSwitchBit[1] == PC6 && kSwitchBit[2] == PC5, "switch pins moved: remap");
    const uint8_t sreg = SREG;
    cli();
    count[0] = g_encoderCount[0];
    count[1] = g_encoderCount[1];
    count[2] = g_encoderCount[2];
    SREG = sreg;
    const uint8_t pins = PINC;
    uint8_t open = 0;
    if (pins & _BV(PC7))
        open |= 1;
    if (pins & _BV(PC6))
        open |= 2;
    if (pins & _BV(PC5))
        open |= 4;
    switchesOpen = open;
}

namespace {
// One column's direction bits (IN1 high: positive duty) and 8-bit magnitude.
inline __attribute__((always_inline)) uint8_t driveBits(int16_t duty, uint8_t in1, uint8_t in2, uint8_t& magnitude) {
    if (duty > 0) {
        magnitude = duty > Hal::kMaxDuty ? static_cast<uint8_t>(Hal::kMaxDuty) : static_cast<uint8_t>(duty);
        return in1;
    }
    if (duty < 0) {
        magnitude = duty < -Hal::kMaxDuty ? static_cast<uint8_t>(Hal::kMaxDuty) : static_cast<uint8_t>(-duty);
        return in2;
    }
    magnitude = 0;
    return 0;
}
} // namespace

// The three columns at once, the same pins and registers as setMotorDuty: the direction bits of
// port A in one write, the three compare registers, the outputs connected in TCCR4A in one write.
void MegaHal::setMotorDuties(const int16_t duty[3]) {
    static_assert(kDirIn1Bit[0] == PA0 && kDirIn2Bit[0] == PA1 && kDirIn1Bit[1] == PA2 && kDirIn2Bit[1] == PA3 &&
                      kDirIn1Bit[2] == PA4 && kDirIn2Bit[2] == PA5,
                  "direction pins moved: remap");
    if (!motorsEnabled_) { // the writes of setMotorDuty(c, 0) for every column
        PORTA = static_cast<uint8_t>(PORTA & ~kDirPortABits);
        OCR4AL = 0;
        OCR4BL = 0;
        OCR4CL = 0;
        const uint8_t sreg = SREG;
        cli();
        TCCR4A = static_cast<uint8_t>(TCCR4A & ~(_BV(COM4A1) | _BV(COM4B1) | _BV(COM4C1)));
        SREG = sreg;
        return;
    }
    uint8_t ma, mb, mc;
    const uint8_t dir =
        static_cast<uint8_t>(driveBits(duty[0], _BV(PA0), _BV(PA1), ma) | driveBits(duty[1], _BV(PA2), _BV(PA3), mb) |
                             driveBits(duty[2], _BV(PA4), _BV(PA5), mc));
    PORTA = static_cast<uint8_t>((PORTA & ~kDirPortABits) | dir);
    OCR4AL = ma; // 8-bit PWM: the high bytes stay 0
    OCR4BL = mb;
    OCR4CL = mc;
    uint8_t com = 0;
    if (ma != 0)
        com |= _BV(COM4A1);
    if (mb != 0)
        com |= _BV(COM4B1);
    if (mc != 0)
        com |= _BV(COM4C1);
    const uint8_t sreg = SREG;
    cli();
    TCCR4A = static_cast<uint8_t>((TCCR4A & ~(_BV(COM4A1) | _BV(COM4B1) | _BV(COM4C1))) | com);
    SREG = sreg;
}

void MegaHal::setServoPulseUs(uint8_t servo, uint16_t pulseUs) {
    if (servo >= 2)
        return;
    uint32_t ticks = static_cast<uint32_t>(pulseUs) * kServoTicksPerUs;
    if (ticks > kServoTop)
        ticks = kServoTop;
    const uint8_t com = servo == 0 ? _BV(COM1A1) : _BV(COM1B1);
    if (servo == 0)
        OCR1A = static_cast<uint16_t>(ticks);
    else
        OCR1B = static_cast<uint16_t>(ticks);
    if (pulseUs == 0)
        TCCR1A = static_cast<uint8_t>(TCCR1A & ~com); // no pulses: the pin idles low
    else
        TCCR1A = static_cast<uint8_t>(TCCR1A | com);
}

size_t MegaHal::serialWrite(const uint8_t* data, size_t length) {
    size_t taken = 0;
    uint8_t head = g_txHead;
    while (taken < length) {
        const uint8_t next = static_cast<uint8_t>((head + 1) & (kTxSize - 1));
        if (next == g_txTail)
            break; // full (one slot stays empty)
        g_txBuffer[head] = data[taken++];
        head = next;
    }
    g_txHead = head;
    if (taken > 0)
        UCSR0B |= _BV(UDRIE0);
    return taken;
}

size_t MegaHal::serialTxFree() {
    return static_cast<uint8_t>((g_txTail - g_txHead - 1) & (kTxSize - 1));
}

bool MegaHal::loadSettings(uint8_t* data, size_t length) {
    if (length > E2END + 1 - kEepromPayloadAddress)
        return false;
    board::SettingsHeader header;
    eeprom_read_block(&header, reinterpret_cast<const void*>(kEepromHeaderAddress), sizeof header);
    eeprom_read_block(data, reinterpret_cast<const void*>(kEepromPayloadAddress), length);
    return board::settingsHeaderMatches(header, data, length);
}

bool MegaHal::storeSettings(const uint8_t* data, size_t length) {
    if (length > E2END + 1 - kEepromPayloadAddress)
        return false;
    // Each changed byte takes 3.4 ms: kick the watchdog as we go.
    const board::SettingsHeader header = board::makeSettingsHeader(data, length);
    const uint8_t* h = reinterpret_cast<const uint8_t*>(&header);
    for (uint16_t i = 0; i < sizeof header; ++i)
        eeprom_update_byte(reinterpret_cast<uint8_t*>(kEepromHeaderAddress + i), i < 2 ? 0xFF : h[i]);
    for (size_t i = 0; i < length; ++i) {
        eeprom_update_byte(reinterpret_cast<uint8_t*>(kEepromPayloadAddress + i), data[i]);
        wdt_reset();
    }
    // The magic goes last: a reset in the middle leaves "nothing valid stored".
    eeprom_update_byte(reinterpret_cast<uint8_t*>(kEepromHeaderAddress), h[0]);
    eeprom_update_byte(reinterpret_cast<uint8_t*>(kEepromHeaderAddress + 1), h[1]);
    eeprom_busy_wait();
    board::SettingsHeader check;
    eeprom_read_block(&check, reinterpret_cast<const void*>(kEepromHeaderAddress), sizeof check);
    return check.magic == header.magic && check.check == header.check && check.length == header.length;
}

void MegaHal::watchdogKick() {
    wdt_reset();
}

void MegaHal::enterCritical() {
    const uint8_t sreg = SREG;
    cli();
    savedSreg_ = sreg;
}

void MegaHal::exitCritical() {
    SREG = savedSreg_;
}

} // namespace mega
} // namespace fw
} // namespace delta
