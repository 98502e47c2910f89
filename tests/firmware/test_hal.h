// A small test board for the firmware core: an ideal first-order runner per column, NC switches, serial capture.
//
// Not the physical plant (that is core/plant behind firmware/sim): each runner's speed
// follows the duty beyond a dead band with a 20 ms lag, enough to home, move and hit switches,
// deterministic and fast. Faults: a broken switch wire, a dead encoder, a jammed runner.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "firmware/core/firmware.h"
#include "firmware/hal/hal.h"

namespace delta::fw::test {

class TestHal final : public Hal {
public:
    // Runner drop in counts (positive down from the switch); the switch is open at drop <= 0.
    double runner[3] = {3000, 3000, 3000};
    double velocity[3] = {0, 0, 0};  // counts/s
    double maxSpeedCountsPerS = 900; // at full duty (about 15 mm/s)
    double deadbandDuty = 12;
    bool brokenWire[3] = {false, false, false};
    bool deadEncoder[3] = {false, false, false};
    bool jammed[3] = {false, false, false};
    int32_t frozen[3] = {0, 0, 0};
    int16_t dutyNow[3] = {0, 0, 0};
    bool enabled = false;
    uint16_t servoUs = 0;
    uint64_t nowUs = 0;
    std::string tx;                    // everything the firmware wrote
    std::vector<uint8_t> stored;       // settings "EEPROM"
    std::vector<std::string> executed; // onLineExecuted log
    int kicks = 0;

    uint32_t micros() override { return static_cast<uint32_t>(nowUs); }
    void setMotorDuty(uint8_t c, int16_t duty) override { dutyNow[c] = duty; }
    void setMotorsEnabled(bool on) override { enabled = on; }
    int32_t encoderCount(uint8_t c) override {
        if (deadEncoder[c])
            return frozen[c];
        return frozen[c] = static_cast<int32_t>(std::floor(runner[c]));
    }
    bool limitSwitchOpen(uint8_t c) override { return brokenWire[c] || runner[c] <= 0; }
    void setServoPulseUs(uint8_t, uint16_t us) override { servoUs = us; }
    size_t txBytesPerMs = 0; // a serial line's pace (0: it takes everything at once)
    size_t txBudget = 0;     // bytes it still takes in this millisecond
    size_t serialWrite(const uint8_t* data, size_t n) override {
        if (txBytesPerMs > 0) {
            n = std::min(n, txBudget);
            txBudget -= n;
        }
        tx.append(reinterpret_cast<const char*>(data), n);
        return n;
    }
    size_t serialTxFree() override { return 64; }
    bool loadSettings(uint8_t* data, size_t n) override {
        if (stored.size() != n)
            return false;
        std::memcpy(data, stored.data(), n);
        return true;
    }
    bool storeSettings(const uint8_t* data, size_t n) override {
        stored.assign(data, data + n);
        return true;
    }
    void watchdogKick() override { ++kicks; }
    void enterCritical() override {}
    void exitCritical() override {}
    const char* boardName() override { return "test"; }
    void onLineExecuted(const char* text) override { executed.emplace_back(text); }

    // Integrates the runners over dt seconds.
    void step(double dt) {
        for (int c = 0; c < 3; ++c) {
            double target = 0;
            const double d = enabled ? dutyNow[c] : 0;
            if (std::fabs(d) > deadbandDuty)
                target = maxSpeedCountsPerS * (d - (d > 0 ? deadbandDuty : -deadbandDuty)) / (255.0 - deadbandDuty);
            velocity[c] += (target - velocity[c]) * dt / 0.02;
            if (jammed[c])
                velocity[c] = 0;
            runner[c] += velocity[c] * dt;
            if (runner[c] < -150) { // the top hard stop, a little above the switch
                runner[c] = -150;
                velocity[c] = 0;
            }
        }
        nowUs += static_cast<uint64_t>(dt * 1e6);
        txBudget = static_cast<size_t>(static_cast<double>(txBytesPerMs) * dt * 1000.0 + 0.5);
    }
};

// Firmware on the test board, stepped 1 ms at a time: tick, then the main loop.
class Rig {
public:
    TestHal hal;
    Firmware fw{hal};

    Rig() { fw.begin(); }

    void send(const std::string& text) {
        for (char ch : text)
            fw.onRxByte(static_cast<uint8_t>(ch));
    }
    void tickOnce() {
        hal.step(0.001);
        fw.controlTick();
        fw.poll();
    }
    void run(int ms) {
        for (int i = 0; i < ms; ++i)
            tickOnce();
    }
    // Runs until `needle` appears in the output after position `from` (or timeout); true if seen.
    bool runUntil(const std::string& needle, int timeoutMs, size_t from = 0) {
        for (int i = 0; i < timeoutMs; ++i) {
            if (hal.tx.find(needle, from) != std::string::npos)
                return true;
            tickOnce();
        }
        return hal.tx.find(needle, from) != std::string::npos;
    }
    // True when a line starting with "ok" was written at or after `from` (a line boundary).
    bool hasOk(size_t from) const {
        size_t p = from;
        while (p < hal.tx.size()) {
            const size_t e = hal.tx.find('\n', p);
            if (e == std::string::npos)
                return false;
            if (hal.tx.compare(p, 2, "ok") == 0)
                return true;
            p = e + 1;
        }
        return false;
    }
    // Sends one line and runs until its ok (or timeout); returns the output it produced.
    std::string command(const std::string& line, int timeoutMs = 2000) {
        const size_t from = hal.tx.size();
        send(line + "\n");
        for (int i = 0; i < timeoutMs && !hasOk(from); ++i)
            tickOnce();
        return hal.tx.substr(from);
    }
    bool home() { return command("G28", 120000).find("Error") == std::string::npos && fw.homed(); }
};

} // namespace delta::fw::test
