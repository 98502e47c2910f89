// Relay autotune analysis and the tuning rules (see autotune.h).
#include "core/control/autotune.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace delta::control {

std::optional<RelayAnalysis> analyseRelay(const std::vector<double>& t, const std::vector<double>& y,
                                          double relayAmplitudePwm, int skipCycles, std::string* error) {
    auto fail = [&](const char* why) -> std::optional<RelayAnalysis> {
        if (error)
            *error = why;
        return std::nullopt;
    };
    if (t.size() != y.size() || t.size() < 8)
        return fail("relay record: too short or columns of unequal length");
    if (!(relayAmplitudePwm > 0))
        return fail("relay record: relay amplitude must be positive");

    // Upward crossings of the mean of the record's second half (the first half holds the start-up).
    const std::size_t n = t.size();
    double mean = 0;
    for (std::size_t i = n / 2; i < n; ++i)
        mean += y[i];
    mean /= double(n - n / 2);
    std::vector<double> up;        // crossing times
    std::vector<std::size_t> upAt; // sample index just after each crossing
    for (std::size_t i = 1; i < n; ++i)
        if (y[i - 1] < mean && y[i] >= mean) {
            up.push_back(t[i - 1] + (mean - y[i - 1]) * (t[i] - t[i - 1]) / (y[i] - y[i - 1]));
            upAt.push_back(i);
        }
    const int crossings = int(up.size());
    const int first = std::max(0, skipCycles);
    if (crossings - first < 3)
        return fail("relay record: fewer than two full oscillation cycles after the start-up");

    RelayAnalysis a;
    double minP = 1e300, maxP = 0, sumP = 0, sumPP = 0;
    for (int c = first; c + 1 < crossings; ++c) {
        const double p = up[std::size_t(c + 1)] - up[std::size_t(c)];
        minP = std::min(minP, p);
        maxP = std::max(maxP, p);
        sumP += p;
        double lo = 1e300, hi = -1e300;
        for (std::size_t i = upAt[std::size_t(c)]; i < upAt[std::size_t(c + 1)]; ++i) {
            lo = std::min(lo, y[i]);
            hi = std::max(hi, y[i]);
        }
        sumPP += hi - lo;
        ++a.cycles;
    }
    a.tuS = sumP / a.cycles;
    a.amplitude = 0.5 * sumPP / a.cycles;
    a.periodSpreadPct = 100.0 * (maxP - minP) / a.tuS;
    if (!(a.amplitude > 0))
        return fail("relay record: no oscillation");
    a.ku = 4.0 * relayAmplitudePwm / (std::numbers::pi * a.amplitude);
    return a;
}

const char* tuningRuleName(TuningRule rule) {
    switch (rule) {
    case TuningRule::ZieglerNichols:
        return "Ziegler–Nichols";
    case TuningRule::PessenIntegral:
        return "Pessen integral";
    case TuningRule::SomeOvershoot:
        return "some overshoot";
    case TuningRule::NoOvershoot:
        return "no overshoot";
    }
    return "?";
}

PidGains tune(TuningRule rule, double ku, double tuS) {
    double kp = 0, ti = 1, td = 0;
    switch (rule) {
    case TuningRule::ZieglerNichols:
        kp = 0.6 * ku;
        ti = tuS / 2;
        td = tuS / 8;
        break;
    case TuningRule::PessenIntegral:
        kp = 0.7 * ku;
        ti = 0.4 * tuS;
        td = 0.15 * tuS;
        break;
    case TuningRule::SomeOvershoot:
        kp = 0.33 * ku;
        ti = tuS / 2;
        td = tuS / 3;
        break;
    case TuningRule::NoOvershoot:
        kp = 0.2 * ku;
        ti = tuS / 2;
        td = tuS / 3;
        break;
    }
    return {kp, kp / ti, kp * td};
}

} // namespace delta::control
