// Arduino Mega 2560 entry point: interrupt handlers (encoders, control tick, USART0) and the main loop around the board
// app.
#include "firmware/boards/common/board_app.h"
#include "firmware/boards/mega2560/mega_hal.h"
#include "firmware/boards/mega2560/pins.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>

namespace delta {
namespace fw {
namespace board {
Hal& boardHal() {
    static mega::MegaHal hal;
    return hal;
}
} // namespace board
} // namespace fw
} // namespace delta

using namespace delta::fw;
using namespace delta::fw::mega;

namespace {

volatile bool g_started = false;

// ×4 quadrature: state = A << 1 | B; A leading B (00 → 10 → 11 → 01) counts up.
const int8_t kQuadratureStep[16] = {
    //  to: 00  01  10  11
    0,  -1, +1, 0,  // from 00
    +1, 0,  0,  -1, // from 01
    -1, 0,  0,  +1, // from 10
    0,  +1, -1, 0,  // from 11
};

inline void decode(uint8_t column, uint8_t now) {
    const uint8_t index = static_cast<uint8_t>(g_encoderState[column] << 2 | now);
    g_encoderCount[column] += kQuadratureStep[index];
    g_encoderState[column] = now;
}

} // namespace

// Disable the watchdog as early as possible: after a watchdog reset it stays on at 15 ms.
extern "C" void deltaEarlyWatchdogOff() __attribute__((naked, used, section(".init3")));
extern "C" void deltaEarlyWatchdogOff() {
    MCUSR = 0;
    wdt_disable();
}

// Column A: INT4 = D2 (A), INT5 = D3 (B).
ISR(INT4_vect) {
    const uint8_t e = PINE;
    decode(0, static_cast<uint8_t>(((e >> PE4) & 1) << 1 | ((e >> PE5) & 1)));
}
ISR(INT5_vect, ISR_ALIASOF(INT4_vect));

// Column B: INT0 = D21 (A), INT1 = D20 (B).
ISR(INT0_vect) {
    const uint8_t d = PIND;
    decode(1, static_cast<uint8_t>(((d >> PD0) & 1) << 1 | ((d >> PD1) & 1)));
}
ISR(INT1_vect, ISR_ALIASOF(INT0_vect));

// Column C: INT2 = D19 (A), INT3 = D18 (B).
ISR(INT2_vect) {
    const uint8_t d = PIND;
    decode(2, static_cast<uint8_t>(((d >> PD2) & 1) << 1 | ((d >> PD3) & 1)));
}
ISR(INT3_vect, ISR_ALIASOF(INT2_vect));

// Control tick at Hal::kControlRateHz. The encoder and serial interrupts may preempt it (so no edge or byte is
// lost while it computes); it never preempts itself: its own interrupt is masked meanwhile.
ISR(TIMER3_COMPA_vect) {
    DELTA_MEGA_TICK_PROBE = 1;
    g_ticks = g_ticks + 1;
    if (g_started) {
        TIMSK3 = 0;
        sei();
        board::appControlTick();
        cli();
        TIMSK3 = _BV(OCIE3A);
    }
    DELTA_MEGA_TICK_PROBE = 0;
}

ISR(USART0_RX_vect) {
    const uint8_t byte = UDR0;
    if (g_started)
        board::appRxByte(byte);
}

ISR(USART0_UDRE_vect) {
    const uint8_t tail = g_txTail;
    if (tail == g_txHead) {
        UCSR0B &= static_cast<uint8_t>(~_BV(UDRIE0));
        return;
    }
    UDR0 = g_txBuffer[tail];
    g_txTail = static_cast<uint8_t>((tail + 1) & (kTxSize - 1));
}

int main() {
    static_cast<MegaHal&>(board::boardHal()).init();
    sei();
    board::appBegin();
    g_started = true;
    for (;;)
        board::appPoll();
}
