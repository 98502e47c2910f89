// Reset and vector table of the SAM3X8E: clocks to 84 MHz, flash wait states, watchdog, .data/.bss, constructors,
// main().
#include "firmware/boards/due/sam3x8e.h"

#include <stdint.h>

using namespace delta::fw::sam;

using Handler = void (*)();

// ARMv7-M vector table: initial stack pointer, 15 system exceptions, then the 45 SAM3X8E
// peripheral IRQs (datasheet §12.21 / §9.1).
struct VectorTable {
    void* initialStack;
    Handler system[15];
    Handler irq[kIrqCount];
};

extern "C" {
extern const VectorTable g_vectorTable;
extern uint32_t __data_load, __data_start, __data_end, __bss_start, __bss_end, __stack_top;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int main();
void deltaResetHandler();
void deltaDefaultHandler();
// Handlers main.cpp defines; the rest fall back to deltaDefaultHandler.
void SysTick_Handler() __attribute__((weak, alias("deltaDefaultHandler")));
void UART_Handler() __attribute__((weak, alias("deltaDefaultHandler")));
void PIOD_Handler() __attribute__((weak, alias("deltaDefaultHandler")));
void HardFault_Handler() __attribute__((weak, alias("deltaDefaultHandler")));
}

namespace {

void initClocks() {
    // Five flash wait states (FWS = 4) for 84 MHz (§45.2, table 45-31), both banks.
    reg(kEefc0 + kEefcFmr) = eefcFmrFws(4);
    reg(kEefc1 + kEefcFmr) = eefcFmrFws(4);
    // 12 MHz crystal on, switch the main clock to it (§28.5.3).
    reg(kCkgrMor) = kCkgrMorKey | ckgrMorMoscxtst(8) | kCkgrMorMoscrcen | kCkgrMorMoscxten;
    while ((reg(kPmcSr) & kPmcSrMoscxts) == 0) {
    }
    reg(kCkgrMor) = kCkgrMorKey | ckgrMorMoscxtst(8) | kCkgrMorMoscrcen | kCkgrMorMoscxten | kCkgrMorMoscsel;
    while ((reg(kPmcSr) & kPmcSrMoscsels) == 0) {
    }
    reg(kPmcMckr) = (reg(kPmcMckr) & ~kPmcMckrCssMask) | kPmcMckrCssMain;
    while ((reg(kPmcSr) & kPmcSrMckrdy) == 0) {
    }
    // PLLA = 12 MHz × (13 + 1) / 1 = 168 MHz; MCK = PLLA / 2 = 84 MHz (§28.7, §28.15.9).
    reg(kCkgrPllar) = ckgrPllar(13, 0x3F, 1);
    while ((reg(kPmcSr) & kPmcSrLocka) == 0) {
    }
    reg(kPmcMckr) = kPmcMckrPresClk2 | kPmcMckrCssMain;
    while ((reg(kPmcSr) & kPmcSrMckrdy) == 0) {
    }
    reg(kPmcMckr) = kPmcMckrPresClk2 | kPmcMckrCssPlla;
    while ((reg(kPmcSr) & kPmcSrMckrdy) == 0) {
    }
}

} // namespace

extern "C" void deltaDefaultHandler() {
    for (;;) {
    }
}

extern "C" void deltaResetHandler() {
    // The watchdog runs from reset (16 s); WDT_MR is write-once: 500 ms (128 / 256 Hz), reset on
    // expiry, halted in debug and idle (§15.4).
    reg(kWdtMr) = wdtMr(128, 128) | kWdtMrWdrsten | kWdtMrWddbghlt | kWdtMrWdidlehlt;

    uint32_t* src = &__data_load;
    for (uint32_t* dst = &__data_start; dst < &__data_end;)
        *dst++ = *src++;
    for (uint32_t* dst = &__bss_start; dst < &__bss_end;)
        *dst++ = 0;

    reg(kScbVtor) = reinterpret_cast<uint32_t>(&g_vectorTable);
    initClocks();
    for (void (**ctor)() = __init_array_start; ctor < __init_array_end; ++ctor)
        (*ctor)();
    main();
    for (;;) {
    }
}

// Placed first in flash by the linker script (.vectors); the reset handler points VTOR at it.
extern "C" __attribute__((section(".vectors"), used)) const VectorTable g_vectorTable = {
    &__stack_top,
    {
        deltaResetHandler,   // 1 reset
        deltaDefaultHandler, // 2 NMI
        HardFault_Handler,   // 3 hard fault
        deltaDefaultHandler, // 4 memory management
        deltaDefaultHandler, // 5 bus fault
        deltaDefaultHandler, // 6 usage fault
        nullptr, nullptr, nullptr, nullptr,
        deltaDefaultHandler, // 11 SVCall
        deltaDefaultHandler, // 12 debug monitor
        nullptr,
        deltaDefaultHandler, // 14 PendSV
        SysTick_Handler,     // 15 SysTick
    },
    {
        deltaDefaultHandler, deltaDefaultHandler, deltaDefaultHandler,
        deltaDefaultHandler, deltaDefaultHandler, // 0–4
        deltaDefaultHandler, deltaDefaultHandler, deltaDefaultHandler,
        UART_Handler,        deltaDefaultHandler, // 5–9
        deltaDefaultHandler, deltaDefaultHandler, deltaDefaultHandler,
        deltaDefaultHandler, PIOD_Handler, // 10–14
        deltaDefaultHandler, deltaDefaultHandler, deltaDefaultHandler,
        deltaDefaultHandler, deltaDefaultHandler, // 15–19
        deltaDefaultHandler, deltaDefaultHandler, deltaDefaultHandler,
        deltaDefaultHandler, deltaDefaultHandler, // 20–24
        deltaDefaultHandler, deltaDefaultHandler, deltaDefaultHandler,
        deltaDefaultHandler, deltaDefaultHandler, // 25–29
        deltaDefaultHandler, deltaDefaultHandler, deltaDefaultHandler,
        deltaDefaultHandler, deltaDefaultHandler, // 30–34
        deltaDefaultHandler, deltaDefaultHandler, deltaDefaultHandler,
        deltaDefaultHandler, deltaDefaultHandler, // 35–39
        deltaDefaultHandler, deltaDefaultHandler, deltaDefaultHandler,
        deltaDefaultHandler, deltaDefaultHandler, // 40–44
    },
};
