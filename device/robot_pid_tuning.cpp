// RobotPidTuning: gains, step captures and relay autotune on the robot, from RobotSession's typed signals.
#include "device/robot_pid_tuning.h"

#include "device/robot_session.h"

#include <algorithm>
#include <cmath>

namespace delta::device {

RobotPidTuning::RobotPidTuning(device::RobotSession* session, QObject* parent) : PidTuning(parent), session_(session) {
    if (!session_)
        return;
    connect(session_, &device::RobotSession::gainsReported, this, &RobotPidTuning::onGains);
    connect(session_, &device::RobotSession::stepCaptured, this, &RobotPidTuning::onCaptured);
    connect(session_, &device::RobotSession::captureFailed, this, &RobotPidTuning::onCaptureFailed);
    connect(session_, &device::RobotSession::autotuneFinished, this, &RobotPidTuning::onAutotune);
    connect(session_, &device::RobotSession::positionChanged, this, &RobotPidTuning::onPosition);
    connect(session_, &device::RobotSession::autotuneSampled, this, &RobotPidTuning::onSample);
    connect(session_, &device::RobotSession::commandFailed, this, &RobotPidTuning::onCommandFailed);
    connect(session_, &device::RobotSession::connected, this, [this] {
        // The friction compensation F of each column, so that applying P, I, D keeps it.
        frictionPwm_.fill(std::nullopt);
        for (int c = 0; c < 3; ++c)
            session_->requestGains(c);
    });
    connect(session_, &device::RobotSession::stateChanged, this, [this](device::RobotState state) {
        if (deliver_ && state == device::RobotState::Idle) {
            const std::function<void()> f = std::move(deliver_);
            deliver_ = nullptr;
            f();
        }
    });
    connect(session_, &device::RobotSession::disconnected, this, [this](const QString& why) {
        const bool wasBusy = busy();
        deliver_ = nullptr;
        frictionPwm_.fill(std::nullopt);
        pendingApply_.fill(std::nullopt);
        pendingStep_.reset();
        if (wasBusy) {
            finish();
            emit failed(tr("Disconnected: %1").arg(why));
        }
    });
    connect(session_, &device::RobotSession::alarmRaised, this, [this](const device::AlarmInfo& a) {
        if (deliver_) { // the result was complete before the alarm: it stands
            const std::function<void()> f = std::move(deliver_);
            deliver_ = nullptr;
            f();
        }
        if (busy()) {
            finish();
            emit failed(tr("Alarm %1: %2").arg(a.code, a.text));
        }
    });
}

void RobotPidTuning::requestGains(int column) {
    if (!session_) {
        emit failed(tr("No robot session."));
        return;
    }
    if (const device::Result r = session_->requestGains(column); !r)
        emit failed(r.message());
}

bool RobotPidTuning::sendGains(int column, const delta::control::PidGains& gains, double frictionPwm) {
    device::ColumnGains g;
    g.column = column;
    g.kp = gains.kp;
    g.ki = gains.ki;
    g.kd = gains.kd;
    g.frictionPwm = frictionPwm;
    if (const device::Result r = session_->setGains(g); !r) {
        emit failed(r.message());
        return false;
    }
    return true;
}

void RobotPidTuning::applyGains(int column, const delta::control::PidGains& gains) {
    if (!session_) {
        emit failed(tr("No robot session."));
        return;
    }
    if (column < 0 || column > 2) {
        emit failed(tr("Cannot set the gains: column %1 does not exist (0..2).").arg(column));
        return;
    }
    const auto c = std::size_t(column);
    if (frictionPwm_[c]) {
        sendGains(column, gains, *frictionPwm_[c]);
        return;
    }
    // F not known yet: read the gains first, apply when they are reported (onGains).
    if (const device::Result r = session_->requestGains(column); !r) {
        emit failed(r.message());
        return;
    }
    pendingApply_[c] = gains;
}

void RobotPidTuning::saveGains() {
    if (!session_) {
        emit failed(tr("No robot session."));
        return;
    }
    if (const device::Result r = session_->storeSettings(); !r) {
        emit failed(r.message());
        return;
    }
    emit message(tr("Settings stored in EEPROM (M500)."));
}

bool RobotPidTuning::refuseUnhomed(const QString& what) {
    if (session_->state() == device::RobotState::Disconnected) {
        emit failed(tr("Cannot %1: not connected.").arg(what));
        return true;
    }
    if (session_->homed() == Homed::No) {
        emit failed(tr("Cannot %1: the robot is not homed (home first).").arg(what));
        return true;
    }
    return false;
}

void RobotPidTuning::runStep(int column, double stepCounts, double durationS) {
    if (!session_) {
        emit failed(tr("No robot session."));
        return;
    }
    if (busy()) {
        emit failed(
            tr("Cannot run a step: a %1 is running.").arg(operation_ == Operation::Step ? tr("step") : tr("autotune")));
        return;
    }
    if (refuseUnhomed(tr("run a step")))
        return;
    const PendingStep step{column, stepCounts, durationS};
    if (column >= 0 && column <= 2 && pendingApply_[std::size_t(column)]) {
        // The gains for this step are waiting for the friction report: the step follows them.
        pendingStep_ = step;
        operation_ = Operation::Step;
        operationColumn_ = column;
        return;
    }
    startStep(step);
}

void RobotPidTuning::startStep(const PendingStep& step) {
    const int durationMs = int(std::lround(step.durationS * 1000));
    const int decimation = std::max(1, (durationMs + kMaxCaptureSamples - 1) / kMaxCaptureSamples);
    if (const device::Result r =
            session_->captureStep(step.column, int(std::lround(step.stepCounts)), durationMs, decimation);
        !r) {
        finish();
        emit failed(r.message());
        return;
    }
    operation_ = Operation::Step;
    operationColumn_ = step.column;
    emit message(tr("Step of %1 counts on column %2 (M1101, a sample every %3 ms)…")
                     .arg(std::lround(step.stepCounts))
                     .arg(QChar('A' + step.column))
                     .arg(decimation));
}

void RobotPidTuning::runAutotune(int column, const AutotuneRequest& request) {
    if (!session_) {
        emit failed(tr("No robot session."));
        return;
    }
    if (busy()) {
        emit failed(
            tr("Cannot autotune: a %1 is running.").arg(operation_ == Operation::Step ? tr("step") : tr("autotune")));
        return;
    }
    if (refuseUnhomed(tr("autotune")))
        return;
    const int relay = int(std::lround(request.relayAmplitudePwm));
    const int hysteresis = int(std::lround(request.hysteresisCounts));
    if (const device::Result r = session_->autotune(column, relay, hysteresis, request.cycles, false); !r) {
        emit failed(r.message());
        return;
    }
    operation_ = Operation::Autotune;
    operationColumn_ = column;
    autotuneCycles_ = request.cycles;
    autotuneClock_.start();
    liveSamples_ = session_->firmware().autotuneSamples;
    emit message(tr("Relay autotune on column %1 (M303 S%2 H%3 N%4)…")
                     .arg(QChar('A' + column))
                     .arg(relay)
                     .arg(hysteresis)
                     .arg(request.cycles));
}

delta::control::StepRecord RobotPidTuning::toRecord(const device::StepCapture& capture) {
    delta::control::StepRecord r;
    const std::size_t n = capture.samples.size();
    r.timeS.reserve(n);
    r.setPoint.reserve(n);
    r.position.reserve(n);
    r.output.reserve(n);
    for (const device::CaptureSample& s : capture.samples) {
        r.timeS.push_back(double(s.timeUs) * 1e-6);
        r.setPoint.push_back(double(s.setpoint));
        r.position.push_back(double(s.position));
        r.output.push_back(double(s.output));
    }
    return r;
}

void RobotPidTuning::deliverWhenIdle(std::function<void()> emitResult) {
    if (session_ && session_->state() == device::RobotState::Idle)
        emitResult();
    else
        deliver_ = std::move(emitResult);
}

void RobotPidTuning::finish() {
    operation_ = Operation::None;
    pendingStep_.reset();
}

void RobotPidTuning::onGains(const device::ColumnGains& g) {
    if (g.column < 0 || g.column > 2)
        return;
    const auto c = std::size_t(g.column);
    frictionPwm_[c] = g.frictionPwm;
    if (pendingApply_[c]) {
        const delta::control::PidGains gains = *pendingApply_[c];
        pendingApply_[c].reset();
        // This report is the firmware's gains before the apply: the one after it follows.
        const bool sent = sendGains(g.column, gains, g.frictionPwm);
        if (pendingStep_ && pendingStep_->column == g.column) {
            const PendingStep step = *pendingStep_;
            pendingStep_.reset();
            operation_ = Operation::None;
            if (sent)
                startStep(step);
            else
                finish();
        }
        return;
    }
    emit gainsReported(g.column, {g.kp, g.ki, g.kd});
}

void RobotPidTuning::onCaptured(const device::StepCapture& capture) {
    if (operation_ != Operation::Step || capture.column != operationColumn_)
        return; // not ours (the console or deltactl asked for it)
    finish();
    deliverWhenIdle([this, column = capture.column, record = toRecord(capture)] { emit stepFinished(column, record); });
}

void RobotPidTuning::onCaptureFailed(const QString& reason) {
    if (operation_ != Operation::Step)
        return;
    finish();
    emit failed(tr("Step on column %1 failed: %2").arg(QChar('A' + operationColumn_)).arg(reason));
}

void RobotPidTuning::onAutotune(const device::AutotuneResult& result) {
    if (operation_ != Operation::Autotune || result.column != operationColumn_)
        return;
    finish();
    delta::control::RelayAnalysis a;
    a.ku = result.ku;
    a.tuS = result.tuS;
    a.amplitude = result.amplitudeCounts;
    // The firmware averages the cycles after the first (the start-up transient) and reports no
    // spread; the cycles are the ones it was asked for.
    a.cycles = autotuneCycles_;
    a.periodSpreadPct = 0;
    deliverWhenIdle([this, column = result.column, a] { emit autotuneFinished(column, a); });
}

void RobotPidTuning::onPosition(const device::RobotPosition& p) {
    if (operation_ != Operation::Autotune || liveSamples_)
        return;
    // A firmware without Cap:AUTOTUNE_SAMPLES sends no relay samples while M303 runs: the live plot
    // is then the session's position telemetry of the column (the M154 auto-report, about once a
    // second), timed by the host's clock on arrival — coarse (aliased when Tu is short); Ku and Tu
    // come from the firmware, which measures every control tick.
    const double t = double(autotuneClock_.nsecsElapsed()) * 1e-9;
    emit autotuneSamples(operationColumn_, {t}, {double(p.counts[std::size_t(operationColumn_)])});
}

void RobotPidTuning::onSample(const device::AutotuneSample& s) {
    // The firmware's own samples (50 Hz, timed by its tick clock): the relay's oscillation as it runs.
    if (operation_ != Operation::Autotune || !liveSamples_ || s.column != operationColumn_)
        return;
    emit autotuneSamples(operationColumn_, {s.timeS}, {double(s.positionCounts)});
}

void RobotPidTuning::onCommandFailed(const QString& command, const QString& reason, RobotOperation op) {
    if (op == RobotOperation::SetGains || op == RobotOperation::ReadGains) {
        for (auto& p : pendingApply_)
            p.reset();
        if (pendingStep_) {
            finish();
            emit failed(tr("The gains for the step were not set: %1").arg(reason));
            return;
        }
        emit failed(tr("%1 failed: %2").arg(command, reason));
    } else if (op == RobotOperation::StoreSettings) {
        emit failed(tr("Storing the settings failed: %1").arg(reason));
    } else if (op == RobotOperation::Autotune && operation_ == Operation::Autotune) {
        finish();
        emit failed(tr("Autotune on column %1 failed: %2").arg(QChar('A' + operationColumn_)).arg(reason));
    }
    // M1101 failures arrive as captureFailed as well: reported there once.
}

} // namespace delta::device
