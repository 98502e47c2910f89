// Travel-order optimisation of pen strokes: nearest neighbour, then 2-opt, with stroke reversal.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace delta {

struct StrokeEnds {
    Eigen::Vector2d first{0, 0}, last{0, 0};
};

// The order in which strokes are drawn and which of them are drawn backwards.
struct TravelPlan {
    std::vector<std::size_t> order; // stroke indices
    std::vector<bool> reversed;     // per position in `order`
};

// Pen-up travel: from `start` to the first stroke, then from each stroke's end to the next start.
double travelLengthMm(const Eigen::Vector2d& start, const std::vector<StrokeEnds>& strokes, const TravelPlan& plan);

// Strokes in the given order, none reversed.
TravelPlan identityPlan(std::size_t count);
// Greedy: always the nearest free stroke end next (either end; taking the far end reverses it).
TravelPlan nearestNeighbourPlan(const Eigen::Vector2d& start, const std::vector<StrokeEnds>& strokes);
// 2-opt on an open path: reversing a run of positions also reverses every stroke in it. Repeats
// passes until no reversal shortens travel (or maxPasses). Returns the number of improvements.
std::size_t improveTwoOpt(const Eigen::Vector2d& start, const std::vector<StrokeEnds>& strokes, TravelPlan& plan,
                          int maxPasses = 50);

} // namespace delta
