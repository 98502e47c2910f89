// Program generators: drawing with travel optimisation, and pick-and-place with explicit grip/release steps.
#include "core/program/generator.h"

#include "core/program/number_format.h"
#include "core/program/travel_order.h"

namespace delta {

namespace {
std::string point(const Eigen::Vector3d& p) {
    return "(" + formatNumber(p.x()) + ", " + formatNumber(p.y()) + ", " + formatNumber(p.z()) + ")";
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
    out.travel.optimisedMm = travelLengthMm(from, ends, plan);

    p.addComment("drawing: " + name + ", " + std::to_string(strokes.size()) + " strokes");
    p.addComment("pen-up travel " + formatNumber(out.travel.optimisedMm, 1) + " mm (in the given order " +
                 formatNumber(out.travel.givenOrderMm, 1) + " mm)");
    if (o.homeFirst)
        p.steps.push_back(Step::home());
    Eigen::Vector3d at = origin;
    bool down = false;
    for (std::size_t k = 0; k < plan.order.size(); ++k) {
        const Stroke& s = strokes[plan.order[k]];
        const bool rev = plan.reversed[k];
        const Eigen::Vector2d first = rev ? s.back() : s.front();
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
            const Eigen::Vector2d q = rev ? s[n - 1 - i] : s[i];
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
    for (std::size_t i = 0; i < job.items.size(); ++i) {
        const PickPlaceItem& item = job.items[i];
        const std::string label = item.label.empty() ? "object " + std::to_string(i + 1) : item.label;
        p.addComment(label + ": pick at " + point(item.pickMm) + ", place at " + point(item.placeMm));
        p.steps.push_back(Step::move(item.pickMm + up, o.travelFeedMmPerS, true));
        p.steps.push_back(Step::move(item.pickMm, o.approachFeedMmPerS, false));
        p.addComment("grip (thesis commandType 2)");
        p.steps.push_back(Step::gripper(true, o.servo, o.gripAngleDeg));
        p.steps.push_back(Step::dwell(o.dwellS));
        p.steps.push_back(Step::move(item.pickMm + up, o.approachFeedMmPerS, false));
        p.steps.push_back(Step::move(item.placeMm + up, o.travelFeedMmPerS, true));
        p.steps.push_back(Step::move(item.placeMm, o.approachFeedMmPerS, false));
        p.addComment("release (thesis commandType 3)");
        p.steps.push_back(Step::gripper(false, o.servo, o.releaseAngleDeg));
        p.steps.push_back(Step::dwell(o.dwellS));
        p.steps.push_back(Step::move(item.placeMm + up, o.approachFeedMmPerS, false));
    }
    return p;
}

} // namespace delta
