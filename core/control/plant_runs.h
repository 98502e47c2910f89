// Offline experiments on the plant model (core/plant): PID step tests, relay autotune and sine-sweep frequency response
// of one column.
//
// The control loop runs as the firmware's does: every tick the column's encoder count is read,
// the controller computes an output in PWM, the driver gets duty = output / pwmFullScale, and the
// plant integrates for one tick. The other two columns stay unpowered (their gear friction holds
// them). Nothing here is timed by a clock: a run is deterministic.
#pragma once

#include "core/control/autotune.h"
#include "core/control/pid.h"
#include "core/control/step_metrics.h"
#include "core/plant/plant_params.h"

#include <complex>
#include <optional>

namespace delta::control {

struct PlantRunConfig {
    int column = 0;            // 0..2 (A, B, C)
    PidConfig pid;             // sample time, limits, derivative filter, friction compensation
    double pwmFullScale = 255; // PWM value that means 100 % duty
    double durationS = 1.0;    // length of the record after the step / relay start
    int decimation = 1;        // record every n-th tick
};

// Step test: the column at rest where the plant starts; at t = 0 its set point steps by
// `stepCounts` from the count it holds. Record: time from the step, set point, position, output.
StepRecord runPlantStep(const plant::Params& params, const PidGains& gains, double stepCounts,
                        const PlantRunConfig& config);

struct RelaySettings {
    double relayAmplitudePwm = 120; // h: the output switches between bias ± h
    double biasPwm = 0;
    double hysteresisCounts = 0; // switch when the error passes ± this
};

// Relay experiment around the count held at the start: output = bias + h while the error is
// above +hysteresis, bias − h below −hysteresis. Record as for the step test (set point constant).
StepRecord runPlantRelay(const plant::Params& params, const RelaySettings& relay, const PlantRunConfig& config);

// Relay experiment and its analysis together.
struct RelayTune {
    StepRecord record;
    std::optional<RelayAnalysis> analysis;
    std::string error;
};
RelayTune relayAutotune(const plant::Params& params, const RelaySettings& relay, const PlantRunConfig& config);

// Frequency response of PWM → counts of one column at `omegaRadPerS`, by simulation: a sine of
// `amplitudePwm` through the tick's zero-order hold, counts read every tick; after
// `settleCycles` the fundamental of the (linearly detrended) counts over `measureCycles` is
// divided by that of the input. Includes everything the loop sees: the hold, the sampling, the
// motor and driver, the friction at that amplitude, the encoder's quantisation.
std::complex<double> plantFrequencyResponse(const plant::Params& params, int column, double omegaRadPerS,
                                            double amplitudePwm, const PlantRunConfig& config, int settleCycles = 4,
                                            int measureCycles = 8);

// The frequency where that response has phase `phaseRad` (in (−π, −π/2): the third quadrant,
// where this integrating plant's phase falls monotonically), by bisection between two frequencies
// that bracket it; with the gain there as Ku = 1 / |G| and Tu = 2π / ω. At −π this is the phase
// crossover. A relay with hysteresis ε oscillates where the phase is −π + asin(ε / a)
// (Åström–Hägglund's describing function), which is how relay results are checked against it.
struct PhasePoint {
    double omegaRadPerS = 0;
    double ku = 0;
    double tuS = 0;
    double phaseRad = 0;
};
std::optional<PhasePoint> plantPhasePoint(const plant::Params& params, int column, double amplitudePwm, double phaseRad,
                                          const PlantRunConfig& config, double omegaLow = 2.0,
                                          double omegaHigh = 150.0);

} // namespace delta::control
