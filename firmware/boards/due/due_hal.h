// The Hal of the Arduino Due: a few register writes per entry (pins.h has the map).
#pragma once

#include "firmware/hal/hal.h"

#include <stddef.h>
#include <stdint.h>

namespace delta {
namespace fw {
namespace due {

class DueHal final : public Hal {
public:
    void init(); // PIO, TC quadrature decoders, PWM, UART, SysTick, NVIC; before interrupts run

    uint32_t micros() override;
    void setMotorDuty(uint8_t column, int16_t duty) override;
    void setMotorsEnabled(bool enabled) override;
    int32_t encoderCount(uint8_t column) override;
    bool limitSwitchOpen(uint8_t column) override;
    void setServoPulseUs(uint8_t servo, uint16_t pulseUs) override;
    size_t serialWrite(const uint8_t* data, size_t length) override;
    size_t serialTxFree() override;
    bool loadSettings(uint8_t* data, size_t length) override;
    bool storeSettings(const uint8_t* data, size_t length) override;
    void watchdogKick() override;
    void enterCritical() override;
    void exitCritical() override;
    const char* boardName() override { return "due"; }

private:
    volatile bool motorsEnabled_ = false;
    uint32_t savedPrimask_ = 0;
};

// Shared with the interrupt handlers in main.cpp.
extern volatile uint32_t g_milliseconds;
extern volatile int32_t g_encoderCountC; // column C: PIO change interrupts
extern volatile uint8_t g_encoderStateC;
constexpr uint32_t kTxSize = 512; // power of two
extern volatile uint8_t g_txBuffer[kTxSize];
extern volatile uint32_t g_txHead; // main loop
extern volatile uint32_t g_txTail; // UART interrupt

} // namespace due
} // namespace fw
} // namespace delta
