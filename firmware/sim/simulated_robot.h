// The simulated robot in one object: the firmware core on the simulator's Hal over the plant, driven in simulated time;
// no threads.
//
// Time advances only in advance(): the plant integrates at its sub-step (0.1 ms), the control
// tick runs every 1 ms of simulated time, the main loop (poll) after every sub-step, and bytes
// written by the host reach the firmware's receive interrupt at their arrival time (at once, or
// paced at a baud rate). Everything is deterministic: the same calls give the same bytes back.
#pragma once

#include "core/plant/plant.h"
#include "firmware/sim/host_hal.h"

#include <algorithm>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace delta::fw {
class Firmware;
}

namespace delta::sim {

struct SimConfig {
    plant::Params params = plant::Params::thesisPrototype();
    HostHalConfig hal;             // hal.baud paces both directions
    double watchdogTimeoutS = 2.0; // board resets when the main loop stops kicking this long
    // Motion disabled (deltasim --instant): the firmware runs unchanged — every line is framed,
    // parsed, planned and logged — but after each control tick the runners are placed exactly
    // on the firmware's set points (an ideal, massless plant), so every move is done as soon as
    // the planner has played it; busy() tells a shell to run the clock flat out meanwhile.
    // Time then advances in whole control ticks (no sub-steps: there is nothing to integrate).
    bool instantMotion = false;
};

class SimulatedRobot {
public:
    explicit SimulatedRobot(const SimConfig& config = SimConfig{});
    ~SimulatedRobot();
    SimulatedRobot(const SimulatedRobot&) = delete;
    SimulatedRobot& operator=(const SimulatedRobot&) = delete;

    // ---- the serial line ------------------------------------------------------------------------
    // Bytes from the host to the firmware. Unpaced: they arrive at the next sub-step; paced:
    // back to back at 10 bits each, after whatever is still on the wire. At most kWireBufferBytes
    // wait on their way (a USB-serial adapter's buffer): write() takes what fits, returns how many
    // it took, and the rest is the caller's to hold back (a port whose buffer is full blocks the
    // sender); writeRoom() says how many fit now.
    static constexpr size_t kWireBufferBytes = 4096;
    size_t write(const uint8_t* data, size_t length);
    size_t write(std::string_view text);
    size_t writeRoom() const { return kWireBufferBytes - std::min(kWireBufferBytes, rx_.size()); }
    // Bytes from the firmware that have crossed the wire; returns how many were copied.
    size_t read(uint8_t* data, size_t capacity);
    std::string readAll();
    size_t available() const;
    size_t pendingToFirmware() const { return rx_.size(); }
    // Paces both directions at `baud` (0: unpaced) from now on.
    void setBaud(double baud);

    // ---- time -----------------------------------------------------------------------------------
    void advance(double seconds);
    double timeS() const { return static_cast<double>(nowNs_) * 1e-9; }
    // True while the firmware has motion (or homing, a jog, a capture, an autotune) to finish,
    // or bytes are still on their way to it.
    bool busy() const;
    const fw::Firmware& firmware() const { return *firmware_; }
    uint64_t timeNs() const { return nowNs_; }

    // ---- the truth, and faults ------------------------------------------------------------------
    plant::Plant& plant() { return plant_; }
    const plant::Plant& plant() const { return plant_; }
    plant::Vec3 effectorMm() const { return plant_.effectorMm(); }
    double runnerDropMm(int column) const { return plant_.dropMm(column); }
    plant::Faults& faults() { return plant_.faults(); }
    HostHal& hal() { return hal_; }

    // Every command line the firmware starts executing (its onLineExecuted hook).
    void setExecutedLineHandler(std::function<void(const std::string&)> handler);

    // Power-cycles the board (not the mechanics): the firmware starts again and prints its banner.
    void resetBoard();
    uint64_t boardResets() const { return boardResets_; }
    uint64_t watchdogResets() const { return watchdogResets_; }

private:
    struct RxByte {
        uint8_t byte;
        uint64_t arrivalNs;
    };
    void startFirmware();
    void deliverDueBytes();
    void followSetpoints();

    SimConfig config_;
    plant::Plant plant_;
    HostHal hal_;
    std::unique_ptr<fw::Firmware> firmware_;
    uint64_t nowNs_ = 0;
    uint64_t residualNs_ = 0; // simulated time asked for but less than a sub-step
    uint64_t subStepNs_ = 0;
    uint64_t tickNs_ = 0;
    uint64_t nextTickNs_ = 0;
    std::deque<RxByte> rx_;
    uint64_t rxWireFreeNs_ = 0; // paced: the host's last byte finishes here
    uint64_t boardResets_ = 0;
    uint64_t watchdogResets_ = 0;
    std::function<void(const std::string&)> lineHandler_;
};

} // namespace delta::sim
