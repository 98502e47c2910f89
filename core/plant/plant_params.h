// Physical parameters of the simulated thesis robot (motors, drivers, drive train, friction, geometry, servo) and their
// key=value file.
//
// Every default is documented with its source in docs/deltasim.md; resources/plant/thesis-prototype.plant
// lists them all. Units are in the names (Mm, V, Ohm, H, Nm, N, S, Us, Deg); positions are runner
// drops in mm below the top platform (positive down), as in core/portable/delta_kinematics.h.
#pragma once

#include "core/base/error.h"
#include "core/portable/delta_kinematics.h"

#include <cstdint>
#include <optional>
#include <set>
#include <string>

namespace delta::plant {

inline constexpr int kColumns = portable::kColumns;

// One column: L298N channel, 12 V gear motor (constants at the gearbox output shaft), belt,
// runner friction, encoder, limit switch and travel.
struct ColumnParams {
    // Motor, referred to the gearbox output shaft.
    double armatureResistanceOhm = 10.0;
    double armatureInductanceH = 0.005;
    double backEmfVsPerRad = 4.90;      // V per rad/s of the output shaft
    double torqueConstantNmPerA = 2.45; // output torque per amp, gearbox efficiency included
    double inertiaKgM2 = 0.05;          // rotor reflected through the gearbox (the load adds m r²)
    double gearCoulombNm = 0.384;       // motor brushes and gearbox, kinetic
    double gearStaticNm = 0.45;         // motor brushes and gearbox, break-away (≥ kinetic)
    double gearViscousNmsPerRad = 0.02; // motor and gearbox, per rad/s of the output shaft
    // Belt and runner.
    double motorPulleyCircumferenceMm = 40.0;    // belt travel per output-shaft turn
    double encoderPulleyCircumferenceMm = 19.56; // belt travel per encoder turn (10000 counts = 163 mm)
    double runnerCoulombN = 12.0;                // kinetic runner friction on the column (B; A and C: 70)
    double runnerStaticN = 16.0;                 // break-away runner friction (≥ kinetic; A and C: 85)
    double runnerViscousNsPerMm = 0.05;
    double movingMassKg = 0.25; // runner + half its link pair + a third of the effector
    // Encoder: 300 PPR, ×4 quadrature.
    int encoderCountsPerRev = 1200;
    int encoderSign = 1; // +1: counts increase as the runner moves down
    int motorSign = 1;   // +1: positive duty moves the runner down
    // Switch and travel [mm of drop].
    double switchTripDropMm = 0.0;   // NC switch opens at and above this drop
    double switchHysteresisMm = 0.2; // closes again below trip + hysteresis
    double topStopDropMm = -3.0;     // hard stop at the top platform
    double bottomStopDropMm = 430.0; // hard stop at the foot of the column
    double initialDropMm = 60.0;     // where the runner is at power-on
};

struct ServoParams {
    double minPulseUs = 544.0;  // pulse for 0° (Arduino Servo library default)
    double maxPulseUs = 2400.0; // pulse for maxAngle
    double maxAngleDeg = 180.0;
    double slewDegPerS = 600.0; // SG90 class: 0.1 s per 60°
    double initialAngleDeg = 90.0;
};

struct Params {
    double supplyVoltageV = 12.0;
    double driverDropV = 2.0; // L298N saturation drop, both transistors of the bridge
    double gravityMPerS2 = 9.81;
    double subStepS = 1e-4;     // fixed integration step
    double bedContactZMm = 0.0; // effector centre cannot go below this Z (the bed)
    ColumnParams column[kColumns];
    portable::Geometry<double> geometry; // the TRUE geometry (may differ from the nominal profile)
    ServoParams servo;

    // The thesis prototype: geometry of §6.1/§7.1, friction A and C rougher than B (§7.1).
    static Params thesisPrototype();
};

// Reads a key=value file onto `params` (keys not in the file keep their value). '#' starts a
// comment; keys are e.g. `supplyVoltageV`, `A.runnerCoulombN`, `servo.slewDegPerS`,
// `A.axisXMm`. A refused file gives core's Error (file, line, field = the key, why; toString() "file:line: key: why")
// and leaves `params` untouched.
// With `geometryOnly` only the true-geometry keys (A.axisXMm, A.axisYMm, A.heightMm, A.linkMm,
// A.effectorOffsetXMm, A.effectorOffsetYMm, and B., C.) are accepted.
std::optional<Error> loadParams(const std::string& path, Params& params, bool geometryOnly = false,
                                std::set<std::string>* keysSet = nullptr);
// `keysSet`, when given, receives the keys the text set (on success only).
std::optional<Error> parseParams(const std::string& text, const std::string& sourceName, Params& params,
                                 bool geometryOnly = false, std::set<std::string>* keysSet = nullptr);

// Writes every key with its value, one a line, in a form loadParams reads back exactly.
std::string formatParams(const Params& params);

// Checks physical sense (positive resistances, static ≥ kinetic friction, travel order, ...).
std::optional<Error> validate(const Params& params, const std::string& sourceName);

// Perturbs the true geometry (column axes, heights, links) with a seeded deterministic
// generator: each value moves by a uniform amount in [−amplitudeMm, amplitudeMm].
void perturbGeometry(Params& params, uint64_t seed, double amplitudeMm);

} // namespace delta::plant
