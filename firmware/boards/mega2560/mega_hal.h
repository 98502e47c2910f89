// The Hal of the Arduino Mega 2560: a few register writes per entry (pins.h has the map and the timers).
#pragma once

#include "firmware/hal/hal.h"

#include <stddef.h>
#include <stdint.h>

namespace delta {
namespace fw {
namespace mega {

class MegaHal final : public Hal {
public:
    void init(); // ports, timers, USART0, encoder interrupts, watchdog; before sei()

    uint32_t micros() override;
    void setMotorDuty(uint8_t column, int16_t duty) override;
    void setMotorsEnabled(bool enabled) override;
    int32_t encoderCount(uint8_t column) override;
    bool limitSwitchOpen(uint8_t column) override;
    void readColumns(int32_t count[3], uint8_t& switchesOpen) override; // one critical section, one PINC read
    void setMotorDuties(const int16_t duty[3]) override;                // one PORTA and one TCCR4A write
    void setServoPulseUs(uint8_t servo, uint16_t pulseUs) override;
    size_t serialWrite(const uint8_t* data, size_t length) override;
    size_t serialTxFree() override;
    bool loadSettings(uint8_t* data, size_t length) override;
    bool storeSettings(const uint8_t* data, size_t length) override;
    void watchdogKick() override;
    void enterCritical() override;
    void exitCritical() override;
    const char* boardName() override { return "mega2560"; }

private:
    bool motorsEnabled_ = false;
    uint8_t savedSreg_ = 0;
};

// Shared with the interrupt handlers in main.cpp.
extern volatile uint32_t g_ticks; // control timer interrupts since start
extern volatile int32_t g_encoderCount[3];
extern volatile uint8_t g_encoderState[3];
constexpr uint8_t kTxSize = 64; // power of two; the core keeps its own larger output ring
extern volatile uint8_t g_txBuffer[kTxSize];
extern volatile uint8_t g_txHead; // written by the main loop
extern volatile uint8_t g_txTail; // written by the UDRE interrupt

} // namespace mega
} // namespace fw
} // namespace delta
