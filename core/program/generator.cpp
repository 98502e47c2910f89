// Program generators: drawing with travel optimisation, and pick-and-place with explicit grip/release steps.
#include "core/program/generator.h"

#include "core/base/number_format.h"
#include "core/program/travel_order.h"

#include <algorithm>
#include <limits>

namespace delta {

namespace {
std::string point(const Eigen::Vector3d& p) {
    return "(" + formatNumber(p.x()) + ", " + formatNumber(p.y()) + ", " + formatNumber(p.z()) + ")";
}
double travelMm(const Eigen::Vector2d& from, const std::vector<Stroke>& strokes) {
    double total = 0;
    Eigen::Vector2d at = from;
    for (const Stroke& s : strokes) {
        total += (s.front() - at).norm();
        at = s.back();
    }
    return total;
}

// A closed stroke can be drawn from any of its vertices: start each at the vertex that makes the
// legs from the previous stroke's end and to the next stroke's start shortest (two passes, since
// a seam moved changes its neighbours' best choice).
void chooseSeams(const Eigen::Vector2d& from, std::vector<Stroke>& strokes) {
    for (int pass = 0; pass < 2; ++pass) {
        for (std::size_t k = 0; k < strokes.size(); ++k) {
            Stroke& s = strokes[k];
            if (s.size() < 4 || s.front() != s.back())
                continue;
            const Eigen::Vector2d before = k == 0 ? from : strokes[k - 1].back();
            const bool hasNext = k + 1 < strokes.size();
            const Eigen::Vector2d next = hasNext ? strokes[k + 1].front() : Eigen::Vector2d::Zero();
            std::size_t best = 0;
            double bestCost = std::numeric_limits<double>::infinity();
            for (std::size_t i = 0; i + 1 < s.size(); ++i) {
                const double cost = (s[i] - before).norm() + (hasNext ? (next - s[i]).norm() : 0.0);
                if (cost < bestCost - 1e-12) {
                    bestCost = cost;
                    best = i;
                }
            }
            if (best == 0)
                continue;
            Stroke rotated(s.begin() + static_cast<std::ptrdiff_t>(best), s.end() - 1);
            rotated.insert(rotated.end(), s.begin(), s.begin() + static_cast<std::ptrdiff_t>(best) + 1);
            s = std::move(rotated);
        }
    }
}

} // namespace

DrawingProgram generateDrawing(const Sketch& sketch, const Eigen::Vector3d& startMm, const Eigen::Vector3d& homeMm) {
    return generateDrawing(flatten(sketch, sketch.drawing.toleranceMm), sketch.drawing, sketch.name, startMm, homeMm);
}

DrawingProgram generateDrawing(const std::vector<Stroke>& strokes, const DrawingOptions& o, const std::string& name,
                               const Eigen::Vector3d& startMm, const Eigen::Vector3d& homeMm) {
    DrawingProgram out;
    Program& p = out.program;
    p.startMm = startMm;
    p.homeMm = homeMm;
    const Eigen::Vector3d origin = o.homeFirst ? homeMm : startMm;

    std::vector<StrokeEnds> ends;
    ends.reserve(strokes.size());
    for (const Stroke& s : strokes)
        ends.push_back({s.front(), s.back()});
    const Eigen::Vector2d from = origin.head<2>();
    TravelPlan plan = identityPlan(strokes.size());
    out.travel.strokes = strokes.size();
    out.travel.givenOrderMm = travelLengthMm(from, ends, plan);
    out.travel.nearestNeighbourMm = out.travel.givenOrderMm;
    if (o.optimiseTravel) {
        plan = nearestNeighbourPlan(from, ends);
        out.travel.nearestNeighbourMm = travelLengthMm(from, ends, plan);
        improveTwoOpt(from, ends, plan);
    }
    out.travel.twoOptMm = travelLengthMm(from, ends, plan);
    std::vector<Stroke> ordered;
    ordered.reserve(strokes.size());
    for (std::size_t k = 0; k < plan.order.size(); ++k) {
        ordered.push_back(strokes[plan.order[k]]);
        if (plan.reversed[k])
            std::reverse(ordered.back().begin(), ordered.back().end());
    }
    if (o.optimiseTravel)
        chooseSeams(from, ordered);
    out.travel.optimisedMm = travelMm(from, ordered);

    p.addComment("drawing: " + name + ", " + std::to_string(strokes.size()) + " strokes");
    p.addComment("pen-up travel " + formatNumber(out.travel.optimisedMm, 1) + " mm (in the given order " +
                 formatNumber(out.travel.givenOrderMm, 1) + " mm)");
    if (o.homeFirst)
        p.steps.push_back(Step::home());
    Eigen::Vector3d at = origin;
    bool down = false;
    for (std::size_t k = 0; k < ordered.size(); ++k) {
        const Stroke& s = ordered[k];
        const Eigen::Vector2d first = s.front();
        const bool joined = down && (first - at.head<2>()).norm() <= o.joinToleranceMm;
        if (!joined) {
            if (down) {
                at.z() = o.penUpZMm;
                p.steps.push_back(Step::pen(false, at, o.travelFeedMmPerS, true));
                ++out.travel.penLifts;
                down = false;
            }
            p.addComment("stroke " + std::to_string(k + 1));
            const Eigen::Vector3d above(first.x(), first.y(), o.penUpZMm);
            if ((above - at).norm() > 0)
                p.steps.push_back(Step::move(above, o.travelFeedMmPerS, true));
            at = above;
            at.z() = o.penDownZMm;
            p.steps.push_back(Step::pen(true, at, o.penFeedMmPerS, false));
            down = true;
        }
        const std::size_t n = s.size();
        for (std::size_t i = 1; i < n; ++i) {
            const Eigen::Vector2d q = s[i];
            at = Eigen::Vector3d(q.x(), q.y(), o.penDownZMm);
            p.steps.push_back(Step::move(at, o.drawFeedMmPerS, false));
        }
    }
    if (down) {
        at.z() = o.penUpZMm;
        p.steps.push_back(Step::pen(false, at, o.travelFeedMmPerS, true));
        ++out.travel.penLifts;
    }
    return out;
}

Program generatePickPlace(const PickPlaceJob& job, const Eigen::Vector3d& startMm, const Eigen::Vector3d& homeMm) {
    const PickPlaceOptions& o = job.options;
    Program p;
    p.startMm = startMm;
    p.homeMm = homeMm;
    p.addComment("pick and place: " + job.name + ", " + std::to_string(job.items.size()) + " objects");
    if (o.homeFirst)
        p.steps.push_back(Step::home());
    p.addComment("release (thesis commandType 3): start with the gripper open");
    p.steps.push_back(Step::gripper(false, o.servo, o.releaseAngleDeg));
    p.steps.push_back(Step::dwell(o.dwellS));
    const Eigen::Vector3d up(0, 0, o.approachHeightMm);
    // Travel above the point, approach, grip or release, dwell, back up.
    auto visit = [&](const Eigen::Vector3d& at, bool grip, double angleDeg, const char* comment) {
        p.steps.push_back(Step::move(at + up, o.travelFeedMmPerS, true));
        p.steps.push_back(Step::move(at, o.approachFeedMmPerS, false));
        p.addComment(comment);
        p.steps.push_back(Step::gripper(grip, o.servo, angleDeg));
        p.steps.push_back(Step::dwell(o.dwellS));
        p.steps.push_back(Step::move(at + up, o.approachFeedMmPerS, false));
    };
    for (std::size_t i = 0; i < job.items.size(); ++i) {
        const PickPlaceItem& item = job.items[i];
        const std::string label = item.label.empty() ? "object " + std::to_string(i + 1) : item.label;
        p.addComment(label + ": pick at " + point(item.pickMm) + ", place at " + point(item.placeMm));
        visit(item.pickMm, true, o.gripAngleDeg, "grip (thesis commandType 2)");
        visit(item.placeMm, false, o.releaseAngleDeg, "release (thesis commandType 3)");
    }
    return p;
}

} // namespace delta
