// The firmware-form column PID (see pid.h).
#include "core/control/pid.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace delta::control {

Pid::Pid(const PidGains& gains, const PidConfig& config) : gains_(gains), config_(config) {}

void Pid::reset(double measurement, double output) {
    integral_ = std::clamp(output, config_.outputMin, config_.outputMax);
    lastMeasurement_ = measurement;
    derivative_ = 0;
    started_ = true;
}

double Pid::update(double setPoint, double measurement) {
    if (!started_)
        reset(measurement);
    const double dt = config_.sampleS;
    const double error = setPoint - measurement;
    integral_ = std::clamp(integral_ + gains_.ki * dt * error, config_.outputMin, config_.outputMax);
    const double rate = (measurement - lastMeasurement_) / dt;
    lastMeasurement_ = measurement;
    if (config_.derivativeFilterHz > 0) {
        // First-order low-pass as the firmware has it (firmware/core/pid.cpp): alpha = dt / (dt + 1/(2π fc)).
        const double tau = 1.0 / (2.0 * std::numbers::pi * config_.derivativeFilterHz);
        const double alpha = dt / (dt + tau);
        derivative_ += alpha * (rate - derivative_);
    } else {
        derivative_ = rate;
    }
    double out = gains_.kp * error + integral_ - gains_.kd * derivative_;
    // Static-friction compensation outside the firmware's ±1.5 count dead band, in the direction
    // the loop pushes.
    if (config_.frictionPwm > 0 && std::abs(error) > 1.5 && out != 0)
        out += out > 0 ? config_.frictionPwm : -config_.frictionPwm;
    return std::clamp(out, config_.outputMin, config_.outputMax);
}

} // namespace delta::control
