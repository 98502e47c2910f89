// Arduino Due entry point: interrupt handlers (control tick, UART, encoder C) and the main loop around the board app.
//
// Built with -DDELTA_DUE_TICK_CYCLES=1 the control tick is timed with the DWT cycle counter and
// the main loop reports "echo:tick cycles last=<n> max=<n> budget=84000" every 5 s.
#include "firmware/boards/common/board_app.h"
#include "firmware/boards/due/due_hal.h"
#include "firmware/boards/due/pins.h"
#include "firmware/boards/due/sam3x8e.h"

namespace delta {
namespace fw {
namespace board {
Hal& boardHal() {
    static due::DueHal hal;
    return hal;
}
} // namespace board
} // namespace fw
} // namespace delta

using namespace delta::fw;
using namespace delta::fw::due;
using namespace delta::fw::sam;

namespace {

volatile bool g_started = false;

// ×4 quadrature as on the Mega: state = A << 1 | B, A leading B counts up.
const int8_t kQuadratureStep[16] = {0, -1, +1, 0, +1, 0, 0, -1, -1, 0, 0, +1, 0, +1, -1, 0};

#if DELTA_DUE_TICK_CYCLES
volatile uint32_t g_tickCyclesLast = 0;
volatile uint32_t g_tickCyclesMax = 0;

void reportTickCycles() {
    static uint32_t nextMs = 5000;
    if (static_cast<int32_t>(g_milliseconds - nextMs) < 0)
        return;
    nextMs += 5000;
    char line[80] = "echo:tick cycles last=";
    auto append = [&line](const char* s) {
        size_t n = 0;
        while (line[n] != '\0')
            ++n;
        while (*s != '\0' && n + 1 < sizeof line)
            line[n++] = *s++;
        line[n] = '\0';
    };
    auto appendNumber = [&append](uint32_t v) {
        char digits[11];
        int i = 10;
        digits[i] = '\0';
        do {
            digits[--i] = static_cast<char>('0' + v % 10);
            v /= 10;
        } while (v != 0);
        append(digits + i);
    };
    appendNumber(g_tickCyclesLast);
    append(" max=");
    appendNumber(g_tickCyclesMax);
    append(" budget=84000\n");
    size_t n = 0;
    while (line[n] != '\0')
        ++n;
    board::boardHal().serialWrite(reinterpret_cast<const uint8_t*>(line), n);
}
#endif

} // namespace

extern "C" void SysTick_Handler() {
    g_milliseconds = g_milliseconds + 1;
    if (!g_started)
        return;
#if DELTA_DUE_TICK_CYCLES
    const uint32_t start = reg(kDwtCyccnt);
#endif
    board::appControlTick();
#if DELTA_DUE_TICK_CYCLES
    const uint32_t cycles = reg(kDwtCyccnt) - start;
    g_tickCyclesLast = cycles;
    if (cycles > g_tickCyclesMax)
        g_tickCyclesMax = cycles;
#endif
}

extern "C" void UART_Handler() {
    const uint32_t status = reg(kUartSr);
    if (status & (kUartSrOvre | kUartSrFrame))
        reg(kUartCr) = kUartCrRststa;
    if (status & kUartSrRxrdy) {
        const uint8_t byte = static_cast<uint8_t>(reg(kUartRhr));
        if (g_started)
            board::appRxByte(byte);
    }
    if ((status & kUartSrTxrdy) && (reg(kUart + 0x10) & kUartSrTxrdy)) { // UART_IMR: TX wanted
        const uint32_t tail = g_txTail;
        if (tail == g_txHead) {
            reg(kUartIdr) = kUartSrTxrdy;
        } else {
            reg(kUartThr) = g_txBuffer[tail];
            g_txTail = (tail + 1) & (kTxSize - 1);
        }
    }
}

extern "C" void PIOD_Handler() {
    const uint32_t changed = reg(kPioD + kPioIsr); // reading clears the change flags
    (void)changed;
    const uint32_t d = reg(kPioD + kPioPdsr);
    const uint8_t now = static_cast<uint8_t>(((d & kEncCPioDA) ? 2 : 0) | ((d & kEncCPioDB) ? 1 : 0));
    g_encoderCountC = g_encoderCountC + kQuadratureStep[g_encoderStateC << 2 | now];
    g_encoderStateC = now;
}

int main() {
#if DELTA_DUE_TICK_CYCLES
    reg(kDemcr) |= kDemcrTrcena;
    reg(kDwtCyccnt) = 0;
    reg(kDwtCtrl) |= kDwtCtrlCyccntena;
#endif
    static_cast<DueHal&>(board::boardHal()).init();
    board::appBegin();
    g_started = true;
    for (;;) {
        board::appPoll();
#if DELTA_DUE_TICK_CYCLES
        reportTickCycles();
#endif
    }
}
