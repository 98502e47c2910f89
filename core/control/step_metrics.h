// Step-response metrics: rise time (10–90 %), overshoot, settling time (2 %), steady-state error and IAE of a sampled
// response.
//
// Definitions (Ogata, Modern Control Engineering, §5-3): with y0 the position when the set point
// steps and yf the final value (mean of the last 5 % of the record), rise time is from the first
// crossing of y0 + 10 % (yf − y0) to the first crossing of y0 + 90 % (yf − y0); overshoot is the
// peak beyond yf in % of (yf − y0); settling time is from the step to the last time the response
// is outside yf ± 2 % |yf − y0|. Crossing times are interpolated linearly between samples.
// Steady-state error is set point − yf (in the record's units, counts for the PID). IAE is
// ∫ |set point − y| dt from the step to the end (trapezoids).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace delta::control {

// A sampled step response: time [s], set point and position [counts], controller output [PWM].
struct StepRecord {
    std::vector<double> timeS;
    std::vector<double> setPoint;
    std::vector<double> position;
    std::vector<double> output; // may be empty

    std::size_t size() const { return timeS.size(); }
};

struct StepMetrics {
    double stepTimeS = 0;                // when the set point stepped
    double initialValue = 0;             // y0
    double finalValue = 0;               // yf
    double setPoint = 0;                 // final set point
    std::optional<double> riseTimeS;     // none when the response never reaches 90 %
    double overshootPct = 0;             // ≥ 0
    double peakTimeS = 0;                // time of the peak after the step (from the step)
    std::optional<double> settlingTimeS; // none when still outside the band at the end
    double steadyStateError = 0;         // set point − yf
    double iae = 0;                      // [counts·s]
};

// Metrics of a record; the step is the first sample whose set point differs from the first
// sample's (or the first sample if the set point never changes). Returns an error message in
// `error` (and nullopt) for records that are too short, unsorted in time, of unequal lengths, or
// without any movement.
std::optional<StepMetrics> stepMetrics(const StepRecord& record, std::string* error = nullptr);

} // namespace delta::control
