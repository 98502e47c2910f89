// The offline PID tuning: step tests and relay autotune on the plant model, replayed for live plotting.
#include "device/pid_tuning.h"

#include <algorithm>

namespace delta::device {

OfflinePidTuning::OfflinePidTuning(QObject* parent)
    : PidTuning(parent), params_(delta::plant::Params::thesisPrototype()) {
    // Start from the firmware's tuned defaults (firmware/core/settings.cpp: Kp 12, Ki 60, Kd 0.3).
    gains_.fill({12.0, 60.0, 0.3});
    replay_.setInterval(33);
    connect(&replay_, &QTimer::timeout, this, &OfflinePidTuning::replayTick);
}

void OfflinePidTuning::requestGains(int column) {
    const int c = std::clamp(column, 0, 2);
    QTimer::singleShot(0, this, [this, c] { emit gainsReported(c, gains_[std::size_t(c)]); });
}

void OfflinePidTuning::applyGains(int column, const delta::control::PidGains& gains) {
    const int c = std::clamp(column, 0, 2);
    gains_[std::size_t(c)] = gains;
    emit gainsReported(c, gains);
}

void OfflinePidTuning::saveGains() {
    emit failed(tr("The plant model has no EEPROM: gains are kept for this session only."));
}

void OfflinePidTuning::runStep(int column, double stepCounts, double durationS) {
    if (replay_.isActive()) {
        emit failed(tr("An autotune is running."));
        return;
    }
    delta::control::PlantRunConfig c = config_;
    c.column = std::clamp(column, 0, 2);
    c.durationS = durationS;
    try {
        const delta::control::StepRecord r =
            delta::control::runPlantStep(params_, gains_[std::size_t(c.column)], stepCounts, c);
        const int col = c.column;
        QTimer::singleShot(0, this, [this, col, r] { emit stepFinished(col, r); });
    } catch (const std::exception& e) {
        emit failed(QString::fromUtf8(e.what()));
    }
}

void OfflinePidTuning::runAutotune(int column, const AutotuneRequest& request) {
    if (replay_.isActive()) {
        emit failed(tr("An autotune is already running."));
        return;
    }
    delta::control::PlantRunConfig c = config_;
    c.column = std::clamp(column, 0, 2);
    delta::control::RelaySettings relay;
    relay.relayAmplitudePwm = request.relayAmplitudePwm;
    relay.hysteresisCounts = request.hysteresisCounts;
    // Run long enough for the start-up and the requested cycles: with a few counts of hysteresis
    // the plant's period is 0.15–0.45 s.
    c.durationS = 0.5 + 0.45 * std::max(2, request.cycles + 2);
    try {
        const delta::control::RelayTune t = delta::control::relayAutotune(params_, relay, c);
        if (!t.analysis) {
            emit failed(QString::fromStdString(t.error));
            return;
        }
        replayRecord_ = t.record;
        replayResult_ = *t.analysis;
        replayColumn_ = c.column;
        replayed_ = 0;
        replayedS_ = -1e-9;
        if (replaySpeed_ <= 0)
            replayTick();
        else
            replay_.start();
    } catch (const std::exception& e) {
        emit failed(QString::fromUtf8(e.what()));
    }
}

void OfflinePidTuning::replayTick() {
    // Each timer tick releases the next `interval × speed` of simulated time, so the plot grows
    // at the chosen pace however long the drawing takes.
    const double stepS = replaySpeed_ <= 0 ? 1e300 : replay_.interval() / 1000.0 * replaySpeed_;
    replayedS_ += stepS;
    const std::size_t n = replayRecord_.size();
    std::size_t until = replayed_;
    while (until < n && replayRecord_.timeS[until] <= replayedS_)
        ++until;
    if (until > replayed_) {
        std::vector<double> t(replayRecord_.timeS.begin() + long(replayed_), replayRecord_.timeS.begin() + long(until));
        std::vector<double> y(replayRecord_.position.begin() + long(replayed_),
                              replayRecord_.position.begin() + long(until));
        replayed_ = until;
        emit autotuneSamples(replayColumn_, t, y);
    }
    if (replayed_ >= n) {
        replay_.stop();
        emit autotuneFinished(replayColumn_, replayResult_);
    }
}

} // namespace delta::device
