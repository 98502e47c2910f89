// SimTransport: the in-process simulated robot (firmware core + plant of firmware/sim) behind the Transport
// interface.
//
// A QTimer advances the simulation at wall-clock time (every tickMs, catching up on the time that
// really passed, at most maxCatchUpS per turn) and hands the firmware's bytes over as they cross
// the simulated wire. No threads.
#pragma once

#include "device/transport.h"
#include "firmware/sim/simulated_robot.h"

#include <QElapsedTimer>
#include <QTimer>

#include <memory>

namespace delta::device {

class SimTransport : public Transport {
    Q_OBJECT
public:
    struct Options {
        sim::SimConfig config;
        int tickMs = 5;
        double maxCatchUpS = 0.2; // a stalled event loop does not make the robot jump
        double speed = 1.0;       // simulated seconds per wall second
    };
    explicit SimTransport(QObject* parent = nullptr);
    explicit SimTransport(Options options, QObject* parent = nullptr);
    ~SimTransport() override;

    Result open() override;
    void close() override;
    bool isOpen() const override;
    void write(const QByteArray& bytes) override;
    QString description() const override;
    double wireBytesPerSecond() const override;

    // The robot while open (null when closed): the plant's truth, faults, the executed-line hook.
    sim::SimulatedRobot* robot() { return robot_.get(); }

private:
    void handOver();
    void tick();

    Options opt_;
    std::unique_ptr<sim::SimulatedRobot> robot_;
    QByteArray
        pending_; // written, not yet taken by the robot's wire (at most 4 KiB wait there), as a port's write buffer
    QTimer timer_;
    QElapsedTimer clock_;
    qint64 lastNs_ = 0;
};

} // namespace delta::device
