// The simulated robot: firmware core + simulator Hal + plant, stepped in simulated time (see simulated_robot.h).
#include "firmware/sim/simulated_robot.h"

#include "firmware/core/firmware.h"

#include <algorithm>
#include <cmath>

namespace delta::sim {

SimulatedRobot::SimulatedRobot(const SimConfig& config)
    : config_(config), plant_(config.params), hal_(plant_, config.hal) {
    subStepNs_ = static_cast<uint64_t>(std::llround(config_.params.subStepS * 1e9));
    tickNs_ = 1000000000ull / fw::Hal::kControlRateHz;
    hal_.setLineHandler([this](const char* text) {
        if (lineHandler_)
            lineHandler_(std::string(text));
    });
    startFirmware();
}

SimulatedRobot::~SimulatedRobot() = default;

void SimulatedRobot::startFirmware() {
    firmware_.reset();
    hal_.resetBoard();
    hal_.setTimeNs(nowNs_);
    nextTickNs_ = nowNs_ + tickNs_;
    firmware_ = std::make_unique<fw::Firmware>(hal_);
    firmware_->begin();
}

void SimulatedRobot::resetBoard() {
    ++boardResets_;
    startFirmware();
}

void SimulatedRobot::setExecutedLineHandler(std::function<void(const std::string&)> handler) {
    lineHandler_ = std::move(handler);
}

void SimulatedRobot::setBaud(double baud) {
    hal_.setBaud(baud);
}

size_t SimulatedRobot::write(const uint8_t* data, size_t length) {
    const double baud = hal_.baud();
    const uint64_t byteNs = baud > 0 ? static_cast<uint64_t>(10.0 * 1e9 / baud + 0.5) : 0;
    length = std::min(length, writeRoom());
    for (size_t i = 0; i < length; ++i) {
        if (byteNs == 0) {
            rx_.push_back({data[i], nowNs_});
            continue;
        }
        // The receive interrupt fires when the byte's stop bit is in.
        rxWireFreeNs_ = std::max(rxWireFreeNs_, nowNs_) + byteNs;
        rx_.push_back({data[i], rxWireFreeNs_});
    }
    return length;
}

size_t SimulatedRobot::write(std::string_view text) {
    return write(reinterpret_cast<const uint8_t*>(text.data()), text.size());
}

size_t SimulatedRobot::read(uint8_t* data, size_t capacity) {
    std::deque<uint8_t>& out = hal_.wireOut();
    const size_t n = std::min(capacity, out.size());
    std::copy_n(out.begin(), n, data);
    out.erase(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n));
    return n;
}

std::string SimulatedRobot::readAll() {
    std::deque<uint8_t>& out = hal_.wireOut();
    std::string text(out.begin(), out.end());
    out.clear();
    return text;
}

size_t SimulatedRobot::available() const {
    return hal_.wireOutSize();
}

void SimulatedRobot::deliverDueBytes() {
    while (!rx_.empty() && rx_.front().arrivalNs <= nowNs_) {
        const uint8_t b = rx_.front().byte;
        rx_.pop_front();
        firmware_->onRxByte(b);
    }
}

bool SimulatedRobot::busy() const {
    return !rx_.empty() || !firmware_->motionDone();
}

void SimulatedRobot::followSetpoints() {
    // The firmware's position is counts from home, the set point too: moving each runner by
    // their difference puts its encoder exactly on the set point.
    double drop[plant::kColumns];
    for (int i = 0; i < plant::kColumns; ++i) {
        const auto c = static_cast<uint8_t>(i);
        const double errorCounts = std::round(firmware_->setpoint(c)) - firmware_->position(c);
        drop[i] = plant_.dropMm(i) + plant_.params().column[i].encoderSign * errorCounts / plant_.countsPerMm(i);
    }
    plant_.placeRunners(drop, false);
}

void SimulatedRobot::advance(double seconds) {
    if (!(seconds > 0))
        return;
    residualNs_ += static_cast<uint64_t>(std::llround(seconds * 1e9));
    const uint64_t watchdogNs = static_cast<uint64_t>(std::llround(config_.watchdogTimeoutS * 1e9));
    // Instant mode has no physics to integrate: it steps from tick to tick (the planner still
    // needs its ticks), ten times fewer main-loop turns for the same simulated time.
    const uint64_t stepNs = config_.instantMotion ? tickNs_ : subStepNs_;
    deliverDueBytes();
    while (residualNs_ >= stepNs) {
        residualNs_ -= stepNs;
        if (!config_.instantMotion)
            plant_.step();
        nowNs_ += stepNs;
        hal_.setTimeNs(nowNs_);
        deliverDueBytes();
        if (nowNs_ >= nextTickNs_) {
            nextTickNs_ += tickNs_;
            firmware_->controlTick();
            if (config_.instantMotion)
                followSetpoints();
        }
        firmware_->poll();
        if (watchdogNs > 0 && hal_.watchdogExpired(watchdogNs)) {
            ++watchdogResets_;
            resetBoard();
        }
    }
}

} // namespace delta::sim
