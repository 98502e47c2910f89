// Step-response metrics of a sampled record (definitions in step_metrics.h).
#include "core/control/step_metrics.h"

#include <algorithm>
#include <cmath>

namespace delta::control {

namespace {

bool fail(std::string* error, const char* why) {
    if (error)
        *error = why;
    return false;
}

// Time at which the segment (t0, y0)–(t1, y1) crosses level, linearly interpolated.
double crossing(double t0, double y0, double t1, double y1, double level) {
    if (y1 == y0)
        return t1;
    return t0 + (level - y0) * (t1 - t0) / (y1 - y0);
}

// Why the record cannot be measured, or null.
const char* recordProblem(const StepRecord& r) {
    const std::size_t n = r.size();
    if (r.setPoint.size() != n || r.position.size() != n || (!r.output.empty() && r.output.size() != n))
        return "step record: columns of unequal length";
    if (n < 3)
        return "step record: fewer than 3 samples";
    for (std::size_t i = 1; i < n; ++i)
        if (!(r.timeS[i] > r.timeS[i - 1]))
            return "step record: time does not increase";
    return nullptr;
}

// Final value: mean over the last 5 % of the record's duration after the step sample k (at least
// the last sample).
double tailMean(const StepRecord& r, std::size_t k, double stepTimeS) {
    const std::size_t n = r.size();
    const double tEnd = r.timeS[n - 1];
    const double tTail = tEnd - 0.05 * (tEnd - stepTimeS);
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t i = n; i-- > k;) {
        if (r.timeS[i] < tTail && count > 0)
            break;
        sum += r.position[i];
        ++count;
    }
    return sum / double(count);
}

// The response from step sample k, normalised: 0 at the step, 1 at the final value.
struct Normalised {
    const StepRecord& r;
    const StepMetrics& m;
    double delta;
    double operator()(std::size_t i) const { return (r.position[i] - m.initialValue) / delta; }
};

// Rise time (10 % to 90 %), peak time and overshoot.
void riseAndPeak(const StepRecord& r, std::size_t k, const Normalised& norm, StepMetrics& m) {
    std::optional<double> t10, t90;
    double peak = -1e300;
    for (std::size_t i = k; i < r.size(); ++i) {
        const double v = norm(i);
        if (i > k) {
            const double u = norm(i - 1);
            if (!t10 && u < 0.1 && v >= 0.1)
                t10 = crossing(r.timeS[i - 1], u, r.timeS[i], v, 0.1);
            if (!t90 && u < 0.9 && v >= 0.9)
                t90 = crossing(r.timeS[i - 1], u, r.timeS[i], v, 0.9);
        }
        if (v > peak) {
            peak = v;
            m.peakTimeS = r.timeS[i] - m.stepTimeS;
        }
    }
    if (t10 && t90)
        m.riseTimeS = *t90 - *t10;
    m.overshootPct = std::max(0.0, (peak - 1.0) * 100.0);
}

// Settling: the last excursion outside ±2 % of the final value.
void settling(const StepRecord& r, std::size_t k, const Normalised& norm, StepMetrics& m) {
    constexpr double band = 0.02;
    const std::size_t n = r.size();
    std::size_t last = n; // last sample outside the band
    for (std::size_t i = n; i-- > k;)
        if (std::abs(norm(i) - 1.0) > band) {
            last = i;
            break;
        }
    if (last == n) {
        m.settlingTimeS = 0.0;
    } else if (last + 1 < n) {
        const double u = norm(last), v = norm(last + 1);
        const double level = u > 1.0 ? 1.0 + band : 1.0 - band;
        m.settlingTimeS = crossing(r.timeS[last], u, r.timeS[last + 1], v, level) - m.stepTimeS;
    }
}

} // namespace

std::optional<StepMetrics> stepMetrics(const StepRecord& r, std::string* error) {
    if (const char* problem = recordProblem(r)) {
        fail(error, problem);
        return std::nullopt;
    }
    const std::size_t n = r.size();
    std::size_t k = 0; // the step sample
    while (k < n && r.setPoint[k] == r.setPoint[0])
        ++k;
    if (k == n)
        k = 0;
    StepMetrics m;
    m.stepTimeS = r.timeS[k];
    m.initialValue = r.position[k];
    m.setPoint = r.setPoint[n - 1];
    m.finalValue = tailMean(r, k, m.stepTimeS);
    m.steadyStateError = m.setPoint - m.finalValue;
    const double delta = m.finalValue - m.initialValue;
    if (delta == 0) {
        fail(error, "step record: the position did not move");
        return std::nullopt;
    }
    const Normalised norm{r, m, delta};
    riseAndPeak(r, k, norm, m);
    settling(r, k, norm, m);
    for (std::size_t i = k + 1; i < n; ++i) {
        const double e0 = std::abs(r.setPoint[i - 1] - r.position[i - 1]);
        const double e1 = std::abs(r.setPoint[i] - r.position[i]);
        m.iae += 0.5 * (e0 + e1) * (r.timeS[i] - r.timeS[i - 1]);
    }
    return m;
}

} // namespace delta::control
