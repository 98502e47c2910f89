// Travel-order optimisation: greedy nearest neighbour over stroke ends, then 2-opt segment reversal.
#include "core/program/travel_order.h"

#include <algorithm>
#include <limits>

namespace delta {

namespace {
Eigen::Vector2d entry(const std::vector<StrokeEnds>& s, const TravelPlan& p, std::size_t k) {
    return p.reversed[k] ? s[p.order[k]].last : s[p.order[k]].first;
}
Eigen::Vector2d exit(const std::vector<StrokeEnds>& s, const TravelPlan& p, std::size_t k) {
    return p.reversed[k] ? s[p.order[k]].first : s[p.order[k]].last;
}
} // namespace

double travelLengthMm(const Eigen::Vector2d& start, const std::vector<StrokeEnds>& strokes, const TravelPlan& plan) {
    double total = 0;
    Eigen::Vector2d at = start;
    for (std::size_t k = 0; k < plan.order.size(); ++k) {
        total += (entry(strokes, plan, k) - at).norm();
        at = exit(strokes, plan, k);
    }
    return total;
}

TravelPlan identityPlan(std::size_t count) {
    TravelPlan p;
    p.order.resize(count);
    for (std::size_t i = 0; i < count; ++i)
        p.order[i] = i;
    p.reversed.assign(count, false);
    return p;
}

TravelPlan nearestNeighbourPlan(const Eigen::Vector2d& start, const std::vector<StrokeEnds>& strokes) {
    TravelPlan p;
    std::vector<bool> used(strokes.size(), false);
    Eigen::Vector2d at = start;
    for (std::size_t n = 0; n < strokes.size(); ++n) {
        double best = std::numeric_limits<double>::infinity();
        std::size_t bestIndex = 0;
        bool bestReversed = false;
        for (std::size_t i = 0; i < strokes.size(); ++i) {
            if (used[i])
                continue;
            const double dFirst = (strokes[i].first - at).squaredNorm();
            const double dLast = (strokes[i].last - at).squaredNorm();
            if (dFirst < best) {
                best = dFirst;
                bestIndex = i;
                bestReversed = false;
            }
            if (dLast < best) {
                best = dLast;
                bestIndex = i;
                bestReversed = true;
            }
        }
        used[bestIndex] = true;
        p.order.push_back(bestIndex);
        p.reversed.push_back(bestReversed);
        at = bestReversed ? strokes[bestIndex].first : strokes[bestIndex].last;
    }
    return p;
}

// Reversing positions i..j replaces the travel legs exit(i−1)→entry(i) and exit(j)→entry(j+1) by
// exit(i−1)→exit(j) and entry(i)→entry(j+1); the legs inside the run keep their lengths.
std::size_t improveTwoOpt(const Eigen::Vector2d& start, const std::vector<StrokeEnds>& strokes, TravelPlan& plan,
                          int maxPasses) {
    const std::size_t n = plan.order.size();
    std::size_t improvements = 0;
    for (int pass = 0; pass < maxPasses; ++pass) {
        bool improved = false;
        for (std::size_t i = 0; i < n; ++i) {
            const Eigen::Vector2d before = i == 0 ? start : exit(strokes, plan, i - 1);
            for (std::size_t j = i; j < n; ++j) {
                const Eigen::Vector2d inI = entry(strokes, plan, i);
                const Eigen::Vector2d outJ = exit(strokes, plan, j);
                double oldLen = (inI - before).norm();
                double newLen = (outJ - before).norm();
                if (j + 1 < n) {
                    const Eigen::Vector2d next = entry(strokes, plan, j + 1);
                    oldLen += (next - outJ).norm();
                    newLen += (next - inI).norm();
                }
                if (newLen < oldLen - 1e-9) {
                    std::reverse(plan.order.begin() + static_cast<std::ptrdiff_t>(i),
                                 plan.order.begin() + static_cast<std::ptrdiff_t>(j + 1));
                    std::reverse(plan.reversed.begin() + static_cast<std::ptrdiff_t>(i),
                                 plan.reversed.begin() + static_cast<std::ptrdiff_t>(j + 1));
                    for (std::size_t k = i; k <= j; ++k)
                        plan.reversed[k] = !plan.reversed[k];
                    ++improvements;
                    improved = true;
                }
            }
        }
        if (!improved)
            break;
    }
    return improvements;
}

} // namespace delta
