// Integration of the plant model declared in plant.h.
#include "core/plant/plant.h"

#include <algorithm>
#include <cmath>

namespace delta::plant {

namespace {
constexpr double kTwoPi = 6.283185307179586;
constexpr double kMmToM = 1e-3;

int64_t quantise(double dropMm, const ColumnParams& c) {
    const double turns = dropMm / c.encoderPulleyCircumferenceMm;
    return static_cast<int64_t>(std::floor(turns * c.encoderCountsPerRev));
}
} // namespace

Plant::Plant(const Params& params) : params_(params), solver_(params.geometry) {
    for (int i = 0; i < kColumns; ++i) {
        const ColumnParams& c = params_.column[i];
        pulleyRadiusMm_[i] = c.motorPulleyCircumferenceMm / kTwoPi;
        dropMm_[i] = c.initialDropMm;
        countOffset_[i] = quantise(dropMm_[i], c);
        encoderCount_[i] = 0;
        pressed_[i] = dropMm_[i] <= c.switchTripDropMm;
    }
    servoAngleDeg_ = params_.servo.initialAngleDeg;
    effectorValid_ = forward(dropMm_, effector_);
}

void Plant::setDuty(int column, double dutyFraction) {
    duty_[column] = std::clamp(dutyFraction, -1.0, 1.0);
}

void Plant::setDriversEnabled(bool enabled) {
    driversEnabled_ = enabled;
}

void Plant::setServoPulseUs(double pulseUs) {
    servoPulseUs_ = pulseUs;
}

bool Plant::switchOpen(int column) const {
    return pressed_[column] || faults_.switchWireBroken[column];
}

double Plant::countsPerMm(int column) const {
    const ColumnParams& c = params_.column[column];
    return c.encoderCountsPerRev / c.encoderPulleyCircumferenceMm;
}

bool Plant::forward(const double drop[kColumns], Vec3& out) const {
    return solver_.solve(drop, out.x, out.y, out.z);
}

bool Plant::configurationOk(const double drop[kColumns], Vec3& effector) const {
    return forward(drop, effector) && effector.z >= params_.bedContactZMm;
}

void Plant::updateEncoder(int column) {
    if (faults_.encoderDead[column])
        return;
    const ColumnParams& c = params_.column[column];
    const int64_t counts = quantise(dropMm_[column], c) - countOffset_[column];
    encoderCount_[column] = static_cast<int32_t>(c.encoderSign * counts);
}

void Plant::placeRunners(const double drop[kColumns], bool resetEncoders) {
    for (int i = 0; i < kColumns; ++i) {
        dropMm_[i] = drop[i];
        omega_[i] = 0;
        current_[i] = 0;
        if (resetEncoders)
            countOffset_[i] = quantise(drop[i], params_.column[i]);
        updateEncoder(i);
        updateSwitch(i);
    }
    effectorValid_ = forward(dropMm_, effector_);
}

void Plant::updateSwitch(int column) {
    const ColumnParams& c = params_.column[column];
    if (!pressed_[column] && dropMm_[column] <= c.switchTripDropMm)
        pressed_[column] = true;
    else if (pressed_[column] && dropMm_[column] > c.switchTripDropMm + c.switchHysteresisMm)
        pressed_[column] = false;
}

void Plant::step() {
    const double dt = params_.subStepS;
    const double available = params_.supplyVoltageV - params_.driverDropV;
    double candidate[kColumns];
    double newOmega[kColumns];
    for (int i = 0; i < kColumns; ++i) {
        stepArmature(i, dt, available);
        newOmega[i] = nextOmega(i, dt);
        candidate[i] = dropMm_[i] + dt * newOmega[i] * pulleyRadiusMm_[i];
        stopAtTravelEnds(i, candidate[i], newOmega[i]);
    }
    acceptMotion(candidate, newOmega);
    stepServo(dt);
    ++steps_;
}

// Armature: the L298N's average output voltage, or an open bridge (coast: the current dies through
// the flyback diodes within a fraction of a sub-step).
void Plant::stepArmature(int i, double dt, double availableV) {
    const ColumnParams& c = params_.column[i];
    open_[i] = !driversEnabled_ || duty_[i] == 0.0 || faults_.motorDisconnected[i];
    if (open_[i]) {
        voltage_[i] = 0;
        current_[i] = 0;
        return;
    }
    voltage_[i] = c.motorSign * duty_[i] * std::max(availableV, 0.0);
    // Implicit in the resistive term: (i' − i)/dt = (V − R i' − Ke ω)/L.
    const double a = dt / c.armatureInductanceH;
    current_[i] =
        (current_[i] + a * (voltage_[i] - c.backEmfVsPerRad * omega_[i])) / (1.0 + a * c.armatureResistanceOhm);
}

// Mechanics at the output shaft: the output rate after one sub-step.
double Plant::nextOmega(int i, double dt) const {
    const ColumnParams& c = params_.column[i];
    const double rM = pulleyRadiusMm_[i] * kMmToM;
    const double inertia = c.inertiaKgM2 + c.movingMassKg * rM * rM;
    const double drive = c.torqueConstantNmPerA * current_[i] + c.movingMassKg * params_.gravityMPerS2 * rM;
    const double viscous = c.gearViscousNmsPerRad + c.runnerViscousNsPerMm * pulleyRadiusMm_[i] * rM;
    const double kinetic = c.gearCoulombNm + c.runnerCoulombN * rM;
    const double breakaway = c.gearStaticNm + c.runnerStaticN * rM;
    const double w = omega_[i];
    if (faults_.runnerJammed[i])
        return 0;
    if (w == 0.0)
        return std::fabs(drive) > breakaway ? dt / inertia * (drive - std::copysign(kinetic, drive)) : 0.0;
    const double wNext = w + dt / inertia * (drive - viscous * w - std::copysign(kinetic, w));
    return (wNext > 0) != (w > 0) ? 0.0 : wNext; // friction cannot reverse the motion: the runner sticks
}

// Hard stops at the travel ends: inelastic.
void Plant::stopAtTravelEnds(int i, double& candidateMm, double& omega) {
    const ColumnParams& c = params_.column[i];
    if (candidateMm < c.topStopDropMm) {
        candidateMm = c.topStopDropMm;
        omega = 0;
        ++hardStopSteps_[i];
    } else if (candidateMm > c.bottomStopDropMm) {
        candidateMm = c.bottomStopDropMm;
        omega = 0;
        ++hardStopSteps_[i];
    }
}

// Link constraint and bed: accept each runner's motion in turn while the mechanism can still be
// assembled; a runner whose motion cannot be accepted is stopped where it was.
void Plant::acceptMotion(const double candidate[kColumns], const double newOmega[kColumns]) {
    double accepted[kColumns] = {dropMm_[0], dropMm_[1], dropMm_[2]};
    Vec3 scratch;
    const bool valid = configurationOk(accepted, scratch);
    for (int i = 0; i < kColumns; ++i) {
        if (candidate[i] == accepted[i]) {
            omega_[i] = newOmega[i];
            continue;
        }
        const double before = accepted[i];
        accepted[i] = candidate[i];
        if (!valid || configurationOk(accepted, scratch)) {
            omega_[i] = newOmega[i];
        } else {
            accepted[i] = before;
            omega_[i] = 0;
            ++constraintSteps_[i];
        }
    }
    for (int i = 0; i < kColumns; ++i) {
        dropMm_[i] = accepted[i];
        updateEncoder(i);
        updateSwitch(i);
    }
    effectorValid_ = forward(dropMm_, effector_);
}

// Servo: slews toward the angle its pulse commands; without pulses it holds.
void Plant::stepServo(double dt) {
    const ServoParams& s = params_.servo;
    if (servoPulseUs_ <= 0)
        return;
    const double fraction = (servoPulseUs_ - s.minPulseUs) / (s.maxPulseUs - s.minPulseUs);
    const double target = std::clamp(fraction, 0.0, 1.0) * s.maxAngleDeg;
    const double maxStep = s.slewDegPerS * dt;
    servoAngleDeg_ += std::clamp(target - servoAngleDeg_, -maxStep, maxStep);
}

void Plant::advance(double seconds) {
    const auto n = static_cast<int64_t>(std::llround(seconds / params_.subStepS));
    for (int64_t k = 0; k < n; ++k)
        step();
}

} // namespace delta::plant
