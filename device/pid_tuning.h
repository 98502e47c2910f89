// PidTuning: the PID experiments the PID panel and others drive — on the robot through RobotSession (RobotPidTuning),
// or on the plant model offline (OfflinePidTuning, here).
#pragma once

#include "core/control/autotune.h"
#include "core/control/pid.h"
#include "core/control/plant_runs.h"
#include "core/control/step_metrics.h"
#include "core/plant/plant_params.h"

#include <QObject>
#include <QString>
#include <QTimer>

#include <array>
#include <vector>

namespace delta::device {

// Relay autotune request: half the relay swing, hysteresis, cycles to run.
struct AutotuneRequest {
    double relayAmplitudePwm = 150;
    double hysteresisCounts = 5;
    int cycles = 8;
};

// The panel's view of a tuning target. Results arrive as signals, never as return values.
class PidTuning : public QObject {
    Q_OBJECT
public:
    using QObject::QObject;
    virtual QString name() const = 0;
    virtual bool canSave() const = 0;
    virtual void requestGains(int column) = 0;
    virtual void applyGains(int column, const delta::control::PidGains& gains) = 0;
    virtual void saveGains() = 0; // to EEPROM (M500) where there is one
    virtual void runStep(int column, double stepCounts, double durationS) = 0;
    virtual void runAutotune(int column, const AutotuneRequest& request) = 0;

signals:
    void gainsReported(int column, const delta::control::PidGains& gains);
    void stepFinished(int column, const delta::control::StepRecord& record);
    // Live relay samples (appended to those sent before) during an autotune.
    void autotuneSamples(int column, const std::vector<double>& timeS, const std::vector<double>& position);
    void autotuneFinished(int column, const delta::control::RelayAnalysis& analysis);
    void failed(const QString& reason);
    void message(const QString& text);
};

// The same experiments on the plant model in core (core/plant, core/control): no robot needed.
// Gains live here per column; relay samples are replayed at about real time so the plot grows live.
class OfflinePidTuning : public PidTuning {
    Q_OBJECT
public:
    explicit OfflinePidTuning(QObject* parent = nullptr);
    QString name() const override { return tr("plant model (offline)"); }
    bool canSave() const override { return false; }
    void requestGains(int column) override;
    void applyGains(int column, const delta::control::PidGains& gains) override;
    void saveGains() override;
    void runStep(int column, double stepCounts, double durationS) override;
    void runAutotune(int column, const AutotuneRequest& request) override;

    void setParams(const delta::plant::Params& params) { params_ = params; }
    const delta::plant::Params& params() const { return params_; }
    void setRunConfig(const delta::control::PlantRunConfig& config) { config_ = config; }
    // Replay pace of the relay oscillation (1: a second of record per second; 0: all at once).
    void setReplaySpeed(double speed) { replaySpeed_ = speed; }

private:
    void replayTick();

    delta::plant::Params params_;
    delta::control::PlantRunConfig config_;
    std::array<delta::control::PidGains, 3> gains_;
    QTimer replay_;
    double replaySpeed_ = 1.0;
    delta::control::StepRecord replayRecord_;
    std::size_t replayed_ = 0;
    double replayedS_ = 0;
    int replayColumn_ = 0;
    delta::control::RelayAnalysis replayResult_;
};

} // namespace delta::device

Q_DECLARE_METATYPE(delta::control::PidGains)
Q_DECLARE_METATYPE(delta::control::StepRecord)
Q_DECLARE_METATYPE(delta::control::RelayAnalysis)
