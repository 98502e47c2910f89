// What a board's interrupts and main loop call: the firmware core, or the bring-up app that exercises the HAL alone.
//
// A board defines boardHal() and calls appBegin() once before enabling interrupts, appRxByte()
// from its serial receive interrupt, appControlTick() from its 1 kHz timer and appPoll() from
// its main loop. core_app.cpp forwards them to delta::fw::Firmware; bringup_app.cpp is a
// ten-command HAL exerciser used to bring up wiring and the emulator harness.
#pragma once

#include "firmware/hal/hal.h"

#include <stdint.h>

namespace delta {
namespace fw {
namespace board {

Hal& boardHal(); // defined by each board

void appBegin();
void appRxByte(uint8_t byte); // serial receive interrupt
void appControlTick();        // control timer interrupt, Hal::kControlRateHz
void appPoll();               // main loop

} // namespace board
} // namespace fw
} // namespace delta
