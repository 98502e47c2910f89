// RobotPidTuning: the PID panel's experiments on the connected robot through device::RobotSession (M301 gains, M500,
// M1101 step capture, M303 relay autotune).
//
// It turns the session's typed signals into the panel's PidTuning signals; it never
// parses firmware text. Only the answers to its own requests are passed on: a capture or an
// autotune started elsewhere (console, deltactl) is not shown as a run. A refusal — by the
// session (not connected, wrong state) or by the firmware (not homed, out of range) — arrives as
// failed(reason) with the session's or firmware's own words.
#pragma once

#include "device/pid_tuning.h"

#include <QElapsedTimer>
#include <QPointer>

#include <array>
#include <functional>
#include <optional>

namespace delta::device {
class RobotSession;
struct AutotuneResult;
struct AutotuneSample;
struct ColumnGains;
struct RobotPosition;
struct StepCapture;
enum class RobotOperation;
} // namespace delta::device

namespace delta::device {

class RobotPidTuning : public PidTuning {
    Q_OBJECT
public:
    // It does not own the session.
    explicit RobotPidTuning(device::RobotSession* session, QObject* parent = nullptr);

    QString name() const override { return tr("robot"); }
    bool canSave() const override { return true; }
    void requestGains(int column) override;
    // M301 C P I D, keeping the column's friction compensation F as the firmware last reported it
    // (the gains are read first when they have not been reported yet).
    void applyGains(int column, const delta::control::PidGains& gains) override;
    void saveGains() override;
    // M1101: the firmware keeps at most a few hundred samples, so the decimation R is chosen to
    // fit the duration into kMaxCaptureSamples.
    void runStep(int column, double stepCounts, double durationS) override;
    // M303 (relay duty S = h, hysteresis H, cycles N); the gains are not applied (U1 is not sent):
    // the panel offers the rules' suggestions.
    void runAutotune(int column, const AutotuneRequest& request) override;

    // The most samples one M1101 may ask for (the host firmware's buffer; docs/protocol.md).
    static constexpr int kMaxCaptureSamples = 500;

    // Converts a capture to the record the metrics and plots use: time [s] from the first tick
    // that acts on the step, set point and position [counts], output [PWM duty].
    static delta::control::StepRecord toRecord(const device::StepCapture& capture);

    // True from a step or autotune request until its result is out (or it failed).
    bool busy() const { return operation_ != Operation::None || bool(deliver_); }

private:
    enum class Operation { None, Step, Autotune };
    // A step asked for while its column's gains were still waiting for the friction report: sent
    // right after those gains, so that it runs with them.
    struct PendingStep {
        int column = 0;
        double stepCounts = 0;
        double durationS = 0;
    };

    void onGains(const device::ColumnGains& gains);
    void onCaptured(const device::StepCapture& capture);
    void onCaptureFailed(const QString& reason);
    void onAutotune(const device::AutotuneResult& result);
    void onPosition(const device::RobotPosition& position);
    void onSample(const device::AutotuneSample& sample);
    void onCommandFailed(const QString& command, const QString& reason, RobotOperation op);
    void finish();
    // Results go out once the session is idle again (it waits for the position report after a
    // capture or an autotune), so that a new request made on the result is not refused.
    void deliverWhenIdle(std::function<void()> emitResult);
    bool sendGains(int column, const delta::control::PidGains& gains, double frictionPwm);
    // Refuses before sending when the session already knows the robot is not homed.
    bool refuseUnhomed(const QString& what);
    void startStep(const PendingStep& step);

    QPointer<device::RobotSession> session_;
    std::array<std::optional<double>, 3> frictionPwm_; // F of M301, per column, as last reported
    std::array<std::optional<delta::control::PidGains>, 3> pendingApply_;
    std::optional<PendingStep> pendingStep_;
    Operation operation_ = Operation::None;
    int operationColumn_ = 0;
    int autotuneCycles_ = 0;
    QElapsedTimer autotuneClock_;
    bool liveSamples_ = false; // the running autotune sends relay samples (else: position telemetry)
    std::function<void()> deliver_;
};

} // namespace delta::device
