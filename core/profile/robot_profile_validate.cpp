// Validation of a RobotProfile: every problem with its values, each naming the column, the field and the reason.
#include "core/profile/profile_text.h"
#include "core/profile/robot_profile.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>

namespace delta {

namespace {

constexpr double kHalfPi = 1.5707963267948966;

// Adds errors for one part of the profile: `path` is the part's JSON path ("columns.A", "wrist"; empty for the
// top level), each error's field the path joined with the key.
struct Checker {
    std::vector<Error>& errors;
    std::string path;

    // An error about `key` of the part, or about the whole part when `key` is empty.
    void add(std::string why, const std::string& key = {}) {
        const std::string field = key.empty() ? path : path.empty() ? key : path + "." + key;
        errors.push_back({{}, 0, 0, field, std::move(why)});
    }
    // False (with an error) when the value is NaN or infinite.
    bool finite(double v, const char* key) {
        if (std::isfinite(v))
            return true;
        add("must be a finite number", key);
        return false;
    }
    // finite() for each (value, JSON key); every one is checked.
    bool allFinite(std::initializer_list<std::pair<double, const char*>> fields) {
        bool all = true;
        for (const auto& [v, field] : fields)
            all &= finite(v, field);
        return all;
    }
};

void validateColumn(const ColumnProfile& c, int index, std::vector<Error>& errors, bool& usable) {
    Checker ck{errors, std::string("columns.") + kColumnNames[index]};
    const size_t before = errors.size();
    const bool finite = ck.allFinite({{c.axisXMm, "axisXMm"},
                                      {c.axisYMm, "axisYMm"},
                                      {c.heightMm, "heightMm"},
                                      {c.linkMm, "linkMm"},
                                      {c.effectorOffsetXMm, "effectorOffsetXMm"},
                                      {c.effectorOffsetYMm, "effectorOffsetYMm"},
                                      {c.minDropMm, "minDropMm"},
                                      {c.maxDropMm, "maxDropMm"},
                                      {c.countsPerMm, "countsPerMm"},
                                      {c.minTiltRad, "minTiltDeg"},
                                      {c.maxTiltRad, "maxTiltDeg"}});
    if (!finite) {
        usable = false;
        return;
    }
    if (c.heightMm <= 0)
        ck.add("height must be positive, got " + text::mm(c.heightMm), "heightMm");
    if (c.linkMm <= 0)
        ck.add("link length must be positive, got " + text::mm(c.linkMm), "linkMm");
    if (c.countsPerMm <= 0)
        ck.add("encoder ratio must be positive, got " + text::num(c.countsPerMm) + " counts per mm", "countsPerMm");
    if (c.direction != 1 && c.direction != -1)
        ck.add("direction must be +1 or -1, got " + std::to_string(c.direction), "direction");
    if (c.minDropMm < 0)
        ck.add("minimum drop must not be negative (above the top platform), got " + text::mm(c.minDropMm), "minDropMm");
    if (c.maxDropMm <= c.minDropMm)
        ck.add("runner travel is empty: maximum drop " + text::mm(c.maxDropMm) + " is not greater than minimum drop " +
                   text::mm(c.minDropMm),
               "maxDropMm");
    else if (c.heightMm > 0 && c.maxDropMm > c.heightMm)
        ck.add("maximum drop " + text::mm(c.maxDropMm) + " goes below the bed (column height " + text::mm(c.heightMm) +
                   ")",
               "maxDropMm");
    if (c.minTiltRad < 0)
        ck.add("minimum tilt must not be negative, got " + text::deg(c.minTiltRad), "minTiltDeg");
    if (c.maxTiltRad > kHalfPi)
        ck.add("maximum tilt must not exceed 90°, got " + text::deg(c.maxTiltRad), "maxTiltDeg");
    if (c.minTiltRad >= c.maxTiltRad)
        ck.add("tilt range is empty: minimum " + text::deg(c.minTiltRad) + " is not below maximum " +
                   text::deg(c.maxTiltRad),
               "maxTiltDeg");
    if (c.linkMm > 0) {
        const double d = std::hypot(c.effectorOffsetXMm - c.axisXMm, c.effectorOffsetYMm - c.axisYMm);
        if (d >= c.linkMm)
            ck.add("link length " + text::mm(c.linkMm) + " cannot reach the workspace centre, " + text::mm(d) + " away",
                   "linkMm");
    }
    if (errors.size() != before)
        usable = false;
}

// Checks that need every column to be sound: a unique FK, and the workspace centre (x = y = 0)
// reachable at some height.
void validateWhole(const RobotProfile& p, std::vector<Error>& errors) {
    Checker ck{errors, ""};
    const portable::ForwardSolver<double> fk(p.geometry<double>());
    if (!fk.valid) {
        ck.add(
            "the column axes (less the effector offsets) lie on one line: the drops do not fix the effector position");
        return;
    }
    double lowZ = p.minZMm, highZ = std::numeric_limits<double>::infinity();
    for (int i = 0; i < kColumnCount; ++i) {
        const ColumnProfile& c = p.columns[i];
        const double d = std::hypot(c.effectorOffsetXMm - c.axisXMm, c.effectorOffsetYMm - c.axisYMm);
        const double s = std::sqrt(c.linkMm * c.linkMm - d * d);
        // drop = H − s − z within [minDrop, maxDrop]  ⇔  z within [H − s − maxDrop, H − s − minDrop]
        lowZ = std::max(lowZ, c.heightMm - s - c.maxDropMm);
        highZ = std::min(highZ, c.heightMm - s - c.minDropMm);
        const double tilt = std::asin(d / c.linkMm);
        const double upper = std::min(c.maxTiltRad, kHalfPi - p.singularityMarginRad);
        if (tilt < c.minTiltRad || tilt > upper)
            Checker{errors, std::string("columns.") + kColumnNames[i]}.add(
                "at the workspace centre the link is tilted " + text::deg(tilt) +
                " from vertical, outside the allowed " + text::deg(c.minTiltRad) + " to " + text::deg(upper));
    }
    if (lowZ > highZ)
        ck.add("the workspace centre cannot be reached at any height: the runner travel and the bed leave Z from " +
               text::mm(lowZ) + " to " + text::mm(highZ));
}

} // namespace

std::vector<Error> validate(const RobotProfile& p) {
    std::vector<Error> errors;
    Checker ck{errors, ""};
    if (p.name.empty())
        ck.add("must not be empty", "name");
    bool usable = true;
    if (!ck.finite(p.minZMm, "minZMm"))
        usable = false;
    if (!ck.finite(p.singularityMarginRad, "singularityMarginDeg")) {
        usable = false;
    } else if (p.singularityMarginRad < 0 || p.singularityMarginRad >= kHalfPi) {
        ck.add("singularity margin must lie in [0°, 90°), got " + text::deg(p.singularityMarginRad),
               "singularityMarginDeg");
        usable = false;
    }
    for (int i = 0; i < kColumnCount; ++i)
        validateColumn(p.columns[i], i, errors, usable);
    if (p.wrist) {
        const WristProfile& w = *p.wrist;
        Checker wk{errors, "wrist"};
        const bool finite = wk.allFinite({{w.a1Mm, "a1Mm"},
                                          {w.a2Mm, "a2Mm"},
                                          {w.theta3MinRad, "theta3MinDeg"},
                                          {w.theta3MaxRad, "theta3MaxDeg"},
                                          {w.theta4MinRad, "theta4MinDeg"},
                                          {w.theta4MaxRad, "theta4MaxDeg"}});
        if (finite) {
            if (w.a1Mm <= 0)
                wk.add("a1 must be positive, got " + text::mm(w.a1Mm), "a1Mm");
            if (w.a2Mm <= 0)
                wk.add("a2 must be positive, got " + text::mm(w.a2Mm), "a2Mm");
            if (w.theta3MinRad >= w.theta3MaxRad)
                wk.add("θ3 range is empty: minimum " + text::deg(w.theta3MinRad) + " is not below maximum " +
                           text::deg(w.theta3MaxRad),
                       "theta3MaxDeg");
            if (w.theta4MinRad >= w.theta4MaxRad)
                wk.add("θ4 range is empty: minimum " + text::deg(w.theta4MinRad) + " is not below maximum " +
                           text::deg(w.theta4MaxRad),
                       "theta4MaxDeg");
        }
    }
    if (usable)
        validateWhole(p, errors);
    return errors;
}

} // namespace delta
