// The simulator's Hal: delta::fw::Hal implemented over the simulated plant, with simulated time, in-memory serial
// queues and a settings file.
//
// Single-threaded: the SimulatedRobot that owns it advances time and calls the firmware's
// onRxByte / controlTick / poll in order, so enter/exitCritical have nothing to guard.
#pragma once

#include "core/plant/plant.h"
#include "firmware/hal/hal.h"

#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

namespace delta::sim {

struct HostHalConfig {
    size_t txBufferBytes = 512; // the firmware's transmit buffer (serialTxFree's capacity)
    double baud = 0;            // > 0: transmitted bytes leave at 10 bits each; 0: at once
    std::string settingsPath;   // settings file; empty: settings live in memory only
};

class HostHal final : public fw::Hal {
public:
    HostHal(plant::Plant& plant, const HostHalConfig& config);

    // ---- fw::Hal ------------------------------------------------------------------------------
    uint32_t micros() override { return static_cast<uint32_t>(nowNs_ / 1000); }
    void setMotorDuty(uint8_t column, int16_t duty) override;
    void setMotorsEnabled(bool enabled) override;
    int32_t encoderCount(uint8_t column) override;
    bool limitSwitchOpen(uint8_t column) override;
    void setServoPulseUs(uint8_t servo, uint16_t pulseUs) override;
    size_t serialWrite(const uint8_t* data, size_t length) override;
    size_t serialTxFree() override;
    bool loadSettings(uint8_t* data, size_t length) override;
    bool storeSettings(const uint8_t* data, size_t length) override;
    void watchdogKick() override {
        lastKickNs_ = nowNs_;
        kicked_ = true;
    }
    void enterCritical() override { ++criticalDepth_; }
    void exitCritical() override { --criticalDepth_; }
    const char* boardName() override { return "host"; }
    void onLineExecuted(const char* text) override;

    // ---- the board side -------------------------------------------------------------------------
    void setTimeNs(uint64_t nowNs); // simulated time; also moves paced bytes onto the wire
    uint64_t timeNs() const { return nowNs_; }
    // Bytes that have left the transmit buffer (crossed the wire), oldest first.
    std::deque<uint8_t>& wireOut() { return wireOut_; }
    size_t wireOutSize() const { return wireOut_.size(); }
    void setLineHandler(std::function<void(const char*)> handler) { lineHandler_ = std::move(handler); }
    // A board reset (watchdog or power cycle): encoders count from zero again, drivers off,
    // transmit buffer cleared; the plant keeps its state.
    void resetBoard();
    // Watchdog: armed by the first kick; true when it has not been kicked for timeoutNs since.
    bool watchdogExpired(uint64_t timeoutNs) const { return kicked_ && nowNs_ - lastKickNs_ > timeoutNs; }
    int16_t motorDuty(int column) const { return duty_[column]; }
    bool motorsEnabled() const { return enabled_; }
    uint16_t servoPulseUs() const { return servoPulseUs_; }
    const std::string& settingsError() const { return settingsError_; }
    void setBaud(double baud) { config_.baud = baud; }
    double baud() const { return config_.baud; }

private:
    uint64_t byteTimeNs() const;

    plant::Plant& plant_;
    HostHalConfig config_;
    uint64_t nowNs_ = 0;
    int16_t duty_[plant::kColumns] = {};
    bool enabled_ = false;
    uint16_t servoPulseUs_ = 0;
    int32_t encoderOffset_[plant::kColumns] = {};
    std::deque<uint8_t> txBuffer_; // in the firmware's buffer, waiting for the wire
    bool onWire_ = false;          // txBuffer_.front() is being shifted out ...
    uint64_t wireDoneNs_ = 0;      // ... and reaches the host at this time
    std::deque<uint8_t> wireOut_;
    std::vector<uint8_t> settings_;
    std::string settingsError_;
    uint64_t lastKickNs_ = 0;
    bool kicked_ = false;
    int criticalDepth_ = 0;
    std::function<void(const char*)> lineHandler_;
};

} // namespace delta::sim
