// The physical plant of the simulated thesis robot: three DC gear motors behind L298N drivers, belts, runners with
// friction, encoders, NC top switches, the link constraint and the servo gripper.
//
// Deterministic: a fixed sub-step (Params::subStepS, default 0.1 ms), semi-implicit Euler, with
// the armature current integrated implicitly (stable for any step against L/R). No threads, no
// clocks, no randomness: the same inputs give the same trajectory bit for bit.
//
// Per column, with θ the gearbox output angle [rad] and ω its rate (positive = runner down):
//   L di/dt = V − R i − Ke ω                                   (armature, Ke at the output shaft)
//   J' dω/dt = Kt i + m g r − b ω − friction                  (J' = J + m r², r = pulley radius)
//   drop = θ r,  counts = ⌊drop · countsPerRev / encoderCircumference⌋ − counts at power-on
// V is the L298N's average output, duty · (supply − drop), or an open circuit (coast) at duty 0
// or with the drivers disabled. Friction is Coulomb with break-away (stick until the drive
// exceeds the static level) plus viscous. The three runner drops set the effector through the
// portable forward kinematics of the TRUE geometry; a runner motion that would pull the links
// apart (no FK solution) or push the effector below the bed is blocked like a hard stop.
#pragma once

#include "core/plant/plant_params.h"

#include <cstdint>

namespace delta::plant {

struct Vec3 {
    double x = 0, y = 0, z = 0;
};

// Faults a test or a user can inject; all off by default.
struct Faults {
    bool switchWireBroken[kColumns] = {false, false, false};  // NC circuit open: reads as pressed
    bool encoderDead[kColumns] = {false, false, false};       // count frozen where it was
    bool motorDisconnected[kColumns] = {false, false, false}; // no current whatever the duty
    bool runnerJammed[kColumns] = {false, false, false};      // runner cannot move at all
};

class Plant {
public:
    explicit Plant(const Params& params);

    const Params& params() const { return params_; }

    // ---- inputs -----------------------------------------------------------------------------
    // Duty of one column's driver as a fraction −1..1 (clamped); sign: positive drives the
    // runner down when motorSign is +1.
    void setDuty(int column, double dutyFraction);
    void setDriversEnabled(bool enabled);
    // Servo pulse width [µs]; 0 means no pulses (the servo holds where it is).
    void setServoPulseUs(double pulseUs);
    Faults& faults() { return faults_; }
    const Faults& faults() const { return faults_; }

    // ---- integration ------------------------------------------------------------------------
    void step();                  // one sub-step
    void advance(double seconds); // whole sub-steps, rounded to the nearest
    double timeS() const { return static_cast<double>(steps_) * params_.subStepS; }
    uint64_t steps() const { return steps_; }

    // ---- what the board sees ----------------------------------------------------------------
    int32_t encoderCount(int column) const { return encoderCount_[column]; }
    // True when the NC switch circuit is open: pressed, or its wire broken.
    bool switchOpen(int column) const;

    // ---- the truth (for tests, calibration, the 3D view) -------------------------------------
    double dropMm(int column) const { return dropMm_[column]; }
    double speedMmPerS(int column) const { return omega_[column] * pulleyRadiusMm_[column]; }
    double currentA(int column) const { return current_[column]; }
    double motorVoltageV(int column) const { return voltage_[column]; } // 0 when open
    bool motorOpen(int column) const { return open_[column]; }
    bool switchPressed(int column) const { return pressed_[column]; } // mechanically, no wiring
    Vec3 effectorMm() const { return effector_; }
    bool effectorValid() const { return effectorValid_; }
    double servoAngleDeg() const { return servoAngleDeg_; }
    // How many sub-steps a column was stopped by a hard stop / by the link constraint or the bed.
    uint64_t hardStopSteps(int column) const { return hardStopSteps_[column]; }
    uint64_t constraintSteps(int column) const { return constraintSteps_[column]; }

    // Effector position for given drops through the true geometry; false where the links
    // cannot meet.
    bool forward(const double drop[kColumns], Vec3& out) const;
    // Counts per mm of runner travel as this plant's encoder and belt give them.
    double countsPerMm(int column) const;

    // Places the runners (test set-up): drops, zero speed and current; the encoders count
    // from where they were (the move is seen as motion) unless resetEncoders; the switches
    // follow with their hysteresis.
    void placeRunners(const double drop[kColumns], bool resetEncoders);

private:
    void updateEncoder(int column);
    void updateSwitch(int column); // NC switch with hysteresis
    bool configurationOk(const double drop[kColumns], Vec3& effector) const;
    // The parts of one step().
    void stepArmature(int column, double dt, double availableV);
    double nextOmega(int column, double dt) const;
    void stopAtTravelEnds(int column, double& candidateMm, double& omega);
    void acceptMotion(const double candidate[kColumns], const double newOmega[kColumns]);
    void stepServo(double dt);

    Params params_;
    portable::ForwardSolver<double> solver_;
    Faults faults_;
    double pulleyRadiusMm_[kColumns] = {};
    double duty_[kColumns] = {};
    bool driversEnabled_ = false;
    double servoPulseUs_ = 0;
    uint64_t steps_ = 0;
    double dropMm_[kColumns] = {};
    double omega_[kColumns] = {};
    double current_[kColumns] = {};
    double voltage_[kColumns] = {};
    bool open_[kColumns] = {true, true, true};
    bool pressed_[kColumns] = {};
    int64_t countOffset_[kColumns] = {};
    int32_t encoderCount_[kColumns] = {};
    Vec3 effector_;
    bool effectorValid_ = false;
    double servoAngleDeg_ = 0;
    uint64_t hardStopSteps_[kColumns] = {};
    uint64_t constraintSteps_[kColumns] = {};
};

} // namespace delta::plant
