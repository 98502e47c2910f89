// SimTransport: SimulatedRobot::advance driven from a QTimer at real time.
#include "device/sim_transport.h"

#include <algorithm>

namespace delta::device {

SimTransport::SimTransport(QObject* parent) : SimTransport(Options{}, parent) {}

SimTransport::SimTransport(Options options, QObject* parent) : Transport(parent), opt_(std::move(options)) {
    timer_.setTimerType(Qt::PreciseTimer);
    connect(&timer_, &QTimer::timeout, this, &SimTransport::tick);
}

SimTransport::~SimTransport() = default;

Result SimTransport::open() {
    if (robot_)
        return Result::success();
    robot_ = std::make_unique<sim::SimulatedRobot>(opt_.config);
    clock_.start();
    lastNs_ = 0;
    timer_.start(std::max(1, opt_.tickMs));
    return Result::success();
}

void SimTransport::close() {
    timer_.stop();
    robot_.reset();
    pending_.clear();
}

bool SimTransport::isOpen() const {
    return robot_ != nullptr;
}

void SimTransport::write(const QByteArray& bytes) {
    if (!robot_)
        return;
    pending_ += bytes;
    handOver();
}

void SimTransport::handOver() {
    if (pending_.isEmpty())
        return;
    const std::size_t taken =
        robot_->write(reinterpret_cast<const uint8_t*>(pending_.constData()), std::size_t(pending_.size()));
    pending_.remove(0, qsizetype(taken));
}

QString SimTransport::description() const {
    return opt_.config.hal.baud > 0 ? QStringLiteral("simulated robot at %1 baud").arg(opt_.config.hal.baud)
                                    : QStringLiteral("simulated robot");
}

double SimTransport::wireBytesPerSecond() const {
    return opt_.config.hal.baud / 10.0;
}

void SimTransport::tick() {
    if (!robot_)
        return;
    const qint64 now = clock_.nsecsElapsed();
    const double wallS = double(now - lastNs_) * 1e-9;
    lastNs_ = now;
    double stepS = std::clamp(wallS * opt_.speed, 0.0, opt_.maxCatchUpS);
    // Motion disabled: while the firmware still has motion to play, run its clock ahead (as
    // deltasim --instant does), so that moves and homing complete at once for the host.
    if (opt_.config.instantMotion && robot_->busy())
        stepS = std::max(stepS, opt_.maxCatchUpS);
    robot_->advance(stepS);
    handOver();
    if (robot_->available() > 0) {
        const std::string out = robot_->readAll();
        emit dataReceived(QByteArray(out.data(), qsizetype(out.size())));
    }
}

} // namespace delta::device
