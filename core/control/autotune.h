// Relay autotune analysis (Åström–Hägglund) and PID tuning rules from the ultimate gain and period.
//
// Åström & Hägglund, "Automatic tuning of simple regulators with specifications on phase and
// amplitude margins", Automatica 20(5), 1984: under relay feedback of amplitude h the loop settles
// into a limit cycle at the phase-crossover frequency; the relay's describing function gives the
// ultimate gain Ku = 4h / (π a), a the oscillation's amplitude (half its peak-to-peak), and the
// ultimate period Tu is the oscillation's period.
#pragma once

#include "core/control/pid.h"

#include <optional>
#include <string>
#include <vector>

namespace delta::control {

struct RelayAnalysis {
    double ku = 0;              // ultimate gain [PWM/count]
    double tuS = 0;             // ultimate period [s]
    double amplitude = 0;       // a: half the peak-to-peak of the position [counts]
    double periodSpreadPct = 0; // (longest − shortest period) / mean, over the cycles used
    int cycles = 0;             // full cycles used
};

// Analyses the position of a relay experiment: the cycles after the first `skipCycles` (the
// start-up transient) are used; Tu is the mean period between upward crossings of the mean
// (interpolated), a half the mean peak-to-peak per cycle. `relayAmplitudePwm` is half the relay's swing
// [PWM]. Needs at least two full cycles after the skipped ones; otherwise nullopt and `error`.
std::optional<RelayAnalysis> analyseRelay(const std::vector<double>& timeS, const std::vector<double>& position,
                                          double relayAmplitudePwm, int skipCycles = 2, std::string* error = nullptr);

// Tuning rules on (Ku, Tu). Each gives Kp, Ti, Td; Ki = Kp/Ti, Kd = Kp·Td.
enum class TuningRule {
    ZieglerNichols, // classic:           Kp 0.6 Ku,  Ti Tu/2,   Td Tu/8
    PessenIntegral, // Pessen:            Kp 0.7 Ku,  Ti 2Tu/5,  Td 3Tu/20
    SomeOvershoot,  //                    Kp 0.33 Ku, Ti Tu/2,   Td Tu/3
    NoOvershoot,    //                    Kp 0.2 Ku,  Ti Tu/2,   Td Tu/3
};
inline constexpr TuningRule kTuningRules[] = {TuningRule::ZieglerNichols, TuningRule::PessenIntegral,
                                              TuningRule::SomeOvershoot, TuningRule::NoOvershoot};

const char* tuningRuleName(TuningRule rule);
PidGains tune(TuningRule rule, double ku, double tuS);

} // namespace delta::control
