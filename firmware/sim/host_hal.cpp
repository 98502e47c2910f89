// The simulator's Hal over the plant (see host_hal.h).
#include "firmware/sim/host_hal.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>

namespace delta::sim {

HostHal::HostHal(plant::Plant& plant, const HostHalConfig& config) : plant_(plant), config_(config) {
    if (!config_.settingsPath.empty()) {
        std::ifstream in(config_.settingsPath, std::ios::binary);
        if (in)
            settings_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    resetBoard();
}

void HostHal::resetBoard() {
    for (int i = 0; i < plant::kColumns; ++i) {
        duty_[i] = 0;
        plant_.setDuty(i, 0.0);
        encoderOffset_[i] = plant_.encoderCount(i);
    }
    enabled_ = false;
    plant_.setDriversEnabled(false);
    servoPulseUs_ = 0;
    plant_.setServoPulseUs(0);
    txBuffer_.clear();
    onWire_ = false;
    kicked_ = false;
    criticalDepth_ = 0;
}

void HostHal::setMotorDuty(uint8_t column, int16_t duty) {
    if (column >= plant::kColumns)
        return;
    duty = std::clamp<int16_t>(duty, -kMaxDuty, kMaxDuty);
    duty_[column] = duty;
    plant_.setDuty(column, static_cast<double>(duty) / kMaxDuty);
}

void HostHal::setMotorsEnabled(bool enabled) {
    enabled_ = enabled;
    plant_.setDriversEnabled(enabled);
}

int32_t HostHal::encoderCount(uint8_t column) {
    if (column >= plant::kColumns)
        return 0;
    return plant_.encoderCount(column) - encoderOffset_[column];
}

bool HostHal::limitSwitchOpen(uint8_t column) {
    return column >= plant::kColumns || plant_.switchOpen(column);
}

void HostHal::setServoPulseUs(uint8_t servo, uint16_t pulseUs) {
    if (servo != 0)
        return;
    servoPulseUs_ = pulseUs;
    plant_.setServoPulseUs(pulseUs);
}

uint64_t HostHal::byteTimeNs() const {
    // 8N1: start bit, 8 data bits, stop bit.
    return config_.baud > 0 ? static_cast<uint64_t>(10.0 * 1e9 / config_.baud + 0.5) : 0;
}

size_t HostHal::serialWrite(const uint8_t* data, size_t length) {
    if (config_.baud <= 0) {
        wireOut_.insert(wireOut_.end(), data, data + length);
        return length;
    }
    const size_t taken = std::min(length, serialTxFree());
    txBuffer_.insert(txBuffer_.end(), data, data + taken);
    if (!onWire_ && !txBuffer_.empty()) { // an idle wire starts the first byte now
        onWire_ = true;
        wireDoneNs_ = nowNs_ + byteTimeNs();
    }
    return taken;
}

size_t HostHal::serialTxFree() {
    if (config_.baud <= 0)
        return config_.txBufferBytes;
    return config_.txBufferBytes - std::min(config_.txBufferBytes, txBuffer_.size());
}

void HostHal::setTimeNs(uint64_t nowNs) {
    nowNs_ = nowNs;
    if (config_.baud <= 0) {
        wireOut_.insert(wireOut_.end(), txBuffer_.begin(), txBuffer_.end());
        txBuffer_.clear();
        onWire_ = false;
        return;
    }
    // The front byte is being shifted out and reaches the host when its stop bit ends; the
    // next one follows back to back.
    while (onWire_ && wireDoneNs_ <= nowNs_) {
        wireOut_.push_back(txBuffer_.front());
        txBuffer_.pop_front();
        onWire_ = !txBuffer_.empty();
        wireDoneNs_ += byteTimeNs();
    }
}

bool HostHal::loadSettings(uint8_t* data, size_t length) {
    if (settings_.size() != length)
        return false;
    std::memcpy(data, settings_.data(), length);
    return true;
}

bool HostHal::storeSettings(const uint8_t* data, size_t length) {
    std::vector<uint8_t> next(data, data + length);
    if (!config_.settingsPath.empty()) {
        std::ofstream out(config_.settingsPath, std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(next.data()), static_cast<std::streamsize>(next.size()));
        if (!out) {
            settingsError_ = "cannot write " + config_.settingsPath;
            return false;
        }
    }
    settings_ = std::move(next);
    return true;
}

void HostHal::onLineExecuted(const char* text) {
    if (lineHandler_)
        lineHandler_(text);
}

} // namespace delta::sim
