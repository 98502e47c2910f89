// The board interface the firmware core runs on; each entry says who calls it and from where.
//
// A board (boards/due, boards/mega2560; the simulator, firmware/sim) implements Hal and drives the core:
//   - its serial receive interrupt calls Firmware::onRxByte() for every byte      (ISR context)
//   - its control timer calls Firmware::controlTick() at Hal::kControlRateHz       (ISR context)
//   - its main loop calls Firmware::poll() as often as it can                      (main loop)
// Everything the core needs from the hardware goes through this interface; the core includes
// nothing board-specific. Like core/portable, this compiles as C++14 for Debian's avr-gcc 5.4.
#pragma once

#include <stddef.h>
#include <stdint.h>

// A board whose CPU cannot run the core's tick at 1 kHz builds with a lower rate (the ATmega2560:
// docs/performance.md, "Firmware on the boards").
#ifndef DELTA_CONTROL_RATE_HZ
#define DELTA_CONTROL_RATE_HZ 1000
#endif

namespace delta {
namespace fw {

class Hal {
public:
    static constexpr uint16_t kControlRateHz = DELTA_CONTROL_RATE_HZ; // control tick rate
    static constexpr int16_t kMaxDuty = 255;                          // motor duty range −kMaxDuty..kMaxDuty

    // Microseconds since start, wrapping. Any context.
    virtual uint32_t micros() = 0;

    // Motor drive of one column (0..2): sign is direction (positive moves the runner down, away
    // from the top switch), magnitude the PWM duty. 0 brakes/coasts as the driver does.
    // Called from the control tick (ISR).
    virtual void setMotorDuty(uint8_t column, int16_t duty) = 0;

    // Enables or disables the motor drivers (L298N enable). Main loop or control tick.
    virtual void setMotorsEnabled(bool enabled) = 0;

    // Quadrature count of one column (×4 decoding; positive = runner moved down), kept by the
    // board's encoder interrupts or hardware decoder; must be read atomically. Control tick.
    virtual int32_t encoderCount(uint8_t column) = 0;

    // Top limit switch of one column, normally closed: true when the circuit is open, which is
    // "pressed" — or a broken wire, which must read the same. Control tick.
    virtual bool limitSwitchOpen(uint8_t column) = 0;

    // The control tick's reads and writes in one call each (it makes them every tick): the three
    // encoder counts and the top switches as a mask (bit c set: column c's switch open), and the
    // three motor duties. The defaults go through the calls above; a board whose calls are costly
    // (the ATmega2560: a virtual call and a critical section each) reads its ports once. Control tick.
    virtual void readColumns(int32_t count[3], uint8_t& switchesOpen) {
        uint8_t open = 0;
        for (uint8_t c = 0; c < 3; ++c) {
            count[c] = encoderCount(c);
            if (limitSwitchOpen(c))
                open = static_cast<uint8_t>(open | (1u << c));
        }
        switchesOpen = open;
    }
    virtual void setMotorDuties(const int16_t duty[3]) {
        for (uint8_t c = 0; c < 3; ++c)
            setMotorDuty(c, duty[c]);
    }

    // Servo pulse width in microseconds (gripper: servo 0). Main loop.
    virtual void setServoPulseUs(uint8_t servo, uint16_t pulseUs) = 0;

    // Queues bytes for the serial port without blocking; returns how many were taken.
    // Main loop only (the core never writes from an ISR).
    virtual size_t serialWrite(const uint8_t* data, size_t length) = 0;

    // Free space in the transmit buffer, bytes. Main loop.
    virtual size_t serialTxFree() = 0;

    // Persistent settings (EEPROM, flash page, or a file on the host). Main loop.
    // load: false when nothing valid is stored. store: false when the write failed.
    virtual bool loadSettings(uint8_t* data, size_t length) = 0;
    virtual bool storeSettings(const uint8_t* data, size_t length) = 0;

    // Watchdog: kicked from the main loop; a board whose watchdog fires resets.
    virtual void watchdogKick() = 0;

    // Interrupts off/on around data shared between ISR and main loop (nesting not required).
    virtual void enterCritical() = 0;
    virtual void exitCritical() = 0;

    // Board name for the banner and M115, e.g. "due", "mega2560", "host".
    virtual const char* boardName() = 0;

    // Test/log hook: a command line taken from the command buffer starts executing (text without
    // the N<n> prefix, checksum/CRC suffix and comment; letters as received). Motion lines count as
    // executed when they enter the planner. Default: nothing. Main loop.
    virtual void onLineExecuted(const char* text) { (void)text; }

protected:
    ~Hal() = default;
};

} // namespace fw
} // namespace delta
