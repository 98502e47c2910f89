// The firmware-in-the-loop rig: the exact Mega 2560 .elf in simavr, wired to the plant model the way docs/boards.md
// wires the real robot.
//
// Every plant sub-step (0.1 ms of emulated time = 1600 CPU cycles at 16 MHz) the rig reads the
// motor drive from the chip's state — Timer4's compare registers OCR4A/B/C (8-bit fast
// PWM, duty = OCR / 255) and the L298N direction pins on PORTA — and the servo pulse from
// Timer1 (OCR1A / 2 µs while OC1A is connected), steps the plant, and feeds back:
//   - encoder edges: the plant's ×4 count is replayed as Gray-code transitions on the INT pins
//     (PE4/PE5, PD0/PD1, PD2/PD3), one transition at a time, spaced so the ISRs keep up;
//   - the NC top switches on PC7/PC6/PC5 (1 = open: pressed or wire broken).
// Inputs are driven through AVR_IOCTL_IOPORT_SET_EXTERNAL plus the pin IRQ, so the firmware's
// own PORT writes (pull-ups) do not override the level. The UART is exposed on a pty (uart_pty).
#pragma once

#include "core/plant/plant.h"

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

struct avr_t;

namespace delta::fil {

// Cycle statistics of the control tick, from the GPIOR0 probe writes (1 on entry, 0 on exit).
struct TickStats {
    uint64_t count = 0;
    uint64_t minCycles = UINT64_MAX;
    uint64_t maxCycles = 0;
    uint64_t totalCycles = 0;
    std::vector<uint32_t> samples; // every tick's cycles (bounded by the run length)
    double meanCycles() const { return count ? static_cast<double>(totalCycles) / static_cast<double>(count) : 0.0; }
    uint64_t percentile(double p) const;
};

// High time and period of one output pin, measured from its level changes.
struct PinWaveform {
    uint64_t risingCycle = 0; // last rising edge
    uint64_t lastHighCycles = 0;
    uint64_t lastPeriodCycles = 0;
    uint64_t edges = 0;
    bool level = false;
};

class MegaRig {
public:
    MegaRig(const plant::Params& params, const std::string& elfPath);
    ~MegaRig();
    MegaRig(const MegaRig&) = delete;
    MegaRig& operator=(const MegaRig&) = delete;

    bool ok() const { return avr_ != nullptr; }
    const std::string& error() const { return error_; }

    // Exposes USART0 on a pty; returns its path (/dev/pts/N) and, when linkPath is not empty,
    // points a symlink there at it. simavr's uart_pty also links /tmp/simavr-uart0.
    std::string openPty(const std::string& linkPath);

    // Runs the CPU until `cycles` more have elapsed (or the firmware stops). False when the
    // core stopped (crashed, sleeping with interrupts off, done).
    bool run(uint64_t cycles);

    uint64_t cycle() const;
    uint32_t frequencyHz() const { return 16000000u; }
    double simTimeS() const;

    plant::Plant& plant() { return plant_; }
    const TickStats& tickStats() const { return ticks_; }
    // A new measurement window: the tick statistics and the profile start again.
    void resetTickStats() {
        ticks_ = TickStats{};
        profile_.clear();
    }
    // Waveforms of the servo (OC1A = PB5) and motor PWM pins (OC4A/B/C = PH3/PH4/PH5).
    const PinWaveform& servoPin() const { return servoPin_; }
    const PinWaveform& pwmPin(int column) const { return pwmPin_[column]; }
    // Statistical profile of the control tick: the program counter (byte address) sampled every
    // 997 cycles (prime: no lock-in with the 16000-cycle tick) while the tick runs.
    void enableTickProfile();
    const std::map<uint32_t, uint64_t>& tickProfile() const { return profile_; }
    // Lowest SRAM address the stack has reached: the lowest stack pointer seen (sampled every
    // 997 cycles and at each tick probe write), extended down through bytes that lost their
    // start-up paint. The firmware's static data ends at 0x200 + (data + bss).
    uint32_t stackLowWater() const;
    uint32_t ramEnd() const;
    // Encoder transitions the rig could not deliver in time (should stay 0).
    uint64_t encoderBacklog(int column) const;

private:
    struct Impl;
    void stepPlant();
    void emitEncoderEdge(int column);
    void setInput(char port, uint8_t bit, bool level);
    void noteStack();

    plant::Plant plant_;
    std::string error_;
    avr_t* avr_ = nullptr;
    std::unique_ptr<Impl> impl_;
    TickStats ticks_;
    uint64_t tickEntryCycle_ = 0;
    bool inTick_ = false;
    PinWaveform servoPin_;
    PinWaveform pwmPin_[plant::kColumns];
    int32_t emitted_[plant::kColumns] = {0, 0, 0};
    uint8_t external_[6] = {}; // driven input levels per port A..F (index port - 'A')
    uint8_t externalMask_[6] = {};
    bool lastSwitchOpen_[plant::kColumns] = {false, false, false};
    std::map<uint32_t, uint64_t> profile_;
    uint32_t stackLow_ = 0xFFFF;
    bool profiling_ = false;

    friend struct RigCallbacks;
};

} // namespace delta::fil
