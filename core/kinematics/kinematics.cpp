// Host kinematics on the portable solvers: counts, reachability messages, Jacobian and its SVD, exact segment check,
// wrist IK.
#include "core/kinematics/kinematics.h"

#include "core/profile/profile_text.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace delta {

namespace {

constexpr double kHalfPi = 1.5707963267948966;

std::string pointText(const Eigen::Vector3d& p) {
    // Appended piece by piece: `"(" + std::string` trips GCC 12's -Wrestrict false positive at -O3.
    std::string s = "(";
    s += text::num(p.x());
    s += ", ";
    s += text::num(p.y());
    s += ", ";
    s += text::num(p.z());
    s += ")";
    return s;
}

// Real roots of a t² + b t + c = 0 (or of the linear equation when a vanishes), appended to out.
void addRoots(double a, double b, double c, std::vector<double>& out) {
    const double scale = std::max({std::abs(a), std::abs(b), std::abs(c)});
    if (scale == 0)
        return;
    if (std::abs(a) <= 1e-14 * scale) {
        if (std::abs(b) > 1e-14 * scale)
            out.push_back(-c / b);
        return;
    }
    const double disc = b * b - 4 * a * c;
    if (disc < 0)
        return;
    // Numerically stable form (no cancellation between −b and sqrt(disc)).
    const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
    out.push_back(q / a);
    if (q != 0)
        out.push_back(c / q);
}

} // namespace

Kinematics::Kinematics(const RobotProfile& profile)
    : profile_(profile), geometry_(profile.geometry<double>()), forward_(geometry_) {}

std::optional<EncoderCounts> Kinematics::inverseCounts(const Eigen::Vector3d& p) const {
    const std::optional<Drops> d = inverse(p);
    if (!d)
        return std::nullopt;
    EncoderCounts c{};
    for (int i = 0; i < kColumnCount; ++i) {
        const double counts = std::round((*d)[i] * profile_.columns[i].countsPerMm);
        if (!(std::abs(counts) < 2147483647.0))
            return std::nullopt;
        c[i] = std::int32_t(counts);
    }
    return c;
}

Drops Kinematics::countsToDrops(const EncoderCounts& counts) const {
    Drops d;
    for (int i = 0; i < kColumnCount; ++i)
        d[i] = double(counts[i]) / profile_.columns[i].countsPerMm;
    return d;
}

std::optional<Eigen::Vector3d> Kinematics::forward(const Drops& drops) const {
    const double d[kColumnCount] = {drops[0], drops[1], drops[2]};
    double x, y, z;
    if (!forward_.solve(d, x, y, z))
        return std::nullopt;
    return Eigen::Vector3d(x, y, z);
}

std::optional<Eigen::Vector3d> Kinematics::forwardCounts(const EncoderCounts& counts) const {
    return forward(countsToDrops(counts));
}

ReachCheck Kinematics::check(const Eigen::Vector3d& p) const {
    const portable::ReachResult<double> r = portable::checkPose(geometry_, p.x(), p.y(), p.z());
    ReachCheck out;
    out.reach = r.reach;
    out.column = r.column;
    out.point = p;
    if (r.reach != Reach::LinkCannotReach)
        out.drops = Drops(r.drop[0], r.drop[1], r.drop[2]);
    if (r.reach != Reach::Ok)
        out.message = describeReach(profile_, p, r.reach, r.column);
    return out;
}

namespace {
// An amount past a limit; ones that round to 0 (a pose just on the limit) still read sensibly.
std::string pastLimit(double mm) {
    return mm < 0.05 ? std::string("less than 0.1 mm") : text::mm(mm);
}
} // namespace

std::string describeReach(const RobotProfile& profile, const Eigen::Vector3d& p, Reach reach, int column) {
    if (reach == Reach::Ok)
        return {};
    if (reach == Reach::BelowBed)
        return "Z " + text::mm(p.z()) + " is below the bed (lowest Z " + text::mm(profile.minZMm) + ")";
    if (column < 0 || column >= kColumnCount)
        return portable::reachName(reach);
    const ColumnProfile& c = profile.columns[size_t(column)];
    const std::string where = std::string("column ") + kColumnNames[column] + ": ";
    const double dx = p.x() + c.effectorOffsetXMm - c.axisXMm, dy = p.y() + c.effectorOffsetYMm - c.axisYMm;
    const double r = std::hypot(dx, dy);
    const double tilt = std::asin(std::min(1.0, r / c.linkMm));
    const double drop = c.heightMm - std::sqrt(std::max(0.0, c.linkMm * c.linkMm - r * r)) - p.z();
    switch (reach) {
    case Reach::LinkCannotReach:
        return where + "the link (" + text::mm(c.linkMm) + ") cannot reach: the effector joint is " + text::mm(r) +
               " from the column axis";
    case Reach::RunnerAboveTravel:
        return where + "the runner would have to go " + pastLimit(c.minDropMm - drop) + " above its top limit (drop " +
               text::mm(drop) + ", travel " + text::num(c.minDropMm) + " to " + text::mm(c.maxDropMm) + ")";
    case Reach::RunnerBelowTravel:
        return where + "the runner would have to go " + pastLimit(drop - c.maxDropMm) +
               " below its bottom limit (drop " + text::mm(drop) + ", travel " + text::num(c.minDropMm) + " to " +
               text::mm(c.maxDropMm) + ")";
    case Reach::LinkTooSteep:
        return where + "the link would tilt " + text::deg(tilt) + " from vertical, steeper than its joint allows (" +
               text::deg(c.minTiltRad) + ")";
    case Reach::LinkTooFlat:
        return where + "the link would tilt " + text::deg(tilt) + " from vertical, flatter than its joint allows (" +
               text::deg(c.maxTiltRad) + ")";
    case Reach::SingularityMargin:
        return where + "the link would tilt " + text::deg(tilt) + " from vertical, within the singularity margin (" +
               text::deg(profile.singularityMarginRad) + " from horizontal)";
    default:
        return where + portable::reachName(reach);
    }
}

std::optional<Eigen::Matrix3d> Kinematics::jacobian(const Eigen::Vector3d& p) const {
    Eigen::Matrix3d j;
    for (int i = 0; i < kColumnCount; ++i) {
        double row[3];
        if (!portable::jacobianRow(geometry_.column[i], p.x(), p.y(), row))
            return std::nullopt;
        j.row(i) << row[0], row[1], row[2];
    }
    return j;
}

double Kinematics::conditionNumber(const Eigen::Vector3d& p) const {
    const std::optional<Eigen::Matrix3d> j = jacobian(p);
    if (!j)
        return std::numeric_limits<double>::infinity();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(*j);
    const Eigen::Vector3d s = svd.singularValues(); // descending
    if (!(s[2] > 0))
        return std::numeric_limits<double>::infinity();
    return s[0] / s[2];
}

SegmentCheck Kinematics::checkSegment(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const {
    SegmentCheck out;
    const Eigen::Vector3d u = to - from;
    auto at = [&](double t) -> Eigen::Vector3d { return t >= 1 ? to : Eigen::Vector3d(from + t * u); };
    // Breakpoints: every parameter where one limit is met with equality. Between two consecutive
    // breakpoints no limit changes side, so one check in the middle covers the whole piece.
    std::vector<double> ts = {0.0, 1.0};
    if (u.squaredNorm() > 0) {
        addRoots(0, u.z(), from.z() - profile_.minZMm, ts); // z(t) = minZ
        const double sSing = std::sin(kHalfPi - profile_.singularityMarginRad);
        for (int i = 0; i < kColumnCount; ++i) {
            const ColumnProfile& c = profile_.columns[size_t(i)];
            const Eigen::Vector2d d0(from.x() + c.effectorOffsetXMm - c.axisXMm,
                                     from.y() + c.effectorOffsetYMm - c.axisYMm);
            const Eigen::Vector2d du(u.x(), u.y());
            const double l2 = c.linkMm * c.linkMm;
            // r²(t) = |d0|² + 2t d0·du + t²|du|² against L² sin²(limit) (limit 90°: the link's reach).
            for (double s : {1.0, std::sin(c.minTiltRad), std::sin(c.maxTiltRad), sSing})
                addRoots(du.squaredNorm(), 2 * d0.dot(du), d0.squaredNorm() - l2 * s * s, ts);
            // drop(t) = H − sqrt(L² − r²(t)) − z(t) = D  ⇒  L² − r²(t) = (H − D − z(t))², a quadratic.
            for (double dLimit : {c.minDropMm, c.maxDropMm}) {
                const double w0 = c.heightMm - dLimit - from.z();
                addRoots(-du.squaredNorm() - u.z() * u.z(), -2 * d0.dot(du) + 2 * w0 * u.z(),
                         l2 - d0.squaredNorm() - w0 * w0, ts);
            }
        }
    }
    ts.erase(std::remove_if(ts.begin(), ts.end(), [](double t) { return !(t >= 0 && t <= 1); }), ts.end());
    std::sort(ts.begin(), ts.end());
    ts.erase(std::unique(ts.begin(), ts.end()), ts.end());
    for (size_t k = 0; k < ts.size(); ++k) {
        ReachCheck r = check(at(ts[k]));
        double tBad = ts[k];
        if (r.ok() && k + 1 < ts.size())
            r = check(at(0.5 * (ts[k] + ts[k + 1])));
        if (r.ok())
            continue;
        out.ok = false;
        out.t = tBad;
        out.point = at(tBad);
        out.reach = r.reach;
        out.column = r.column;
        out.message = "the segment " +
                      (tBad == 0 ? std::string("starts outside the workspace at ")
                                 : "leaves the workspace at " + text::num(100 * tBad) + " % ") +
                      pointText(out.point) + ": " + r.message;
        return out;
    }
    out.point = to;
    return out;
}

WristSolution Kinematics::wristInverse(const Eigen::Vector3d& tool) const {
    WristSolution out;
    if (!profile_.wrist) {
        out.reach = WristReach::NoWrist;
        out.message = "the profile has no wrist";
        return out;
    }
    const WristProfile& w = *profile_.wrist;
    // Eq. 5.11: yaw from the tool point's direction in the bed plane, measured from +Y towards +X.
    const double theta3 = std::atan2(tool.x(), tool.y());
    // Eq. 5.12 in law-of-cosines form (DH table of Fig. 5.7: a1 then a2): |p|² = a1² + a2² + 2 a1 a2 cos θ4.
    const double dCos = (tool.squaredNorm() - w.a1Mm * w.a1Mm - w.a2Mm * w.a2Mm) / (2 * w.a1Mm * w.a2Mm);
    if (!(std::abs(dCos) <= 1)) {
        out.reach = WristReach::OutOfReach;
        out.message = "the tool point is " + text::mm(tool.norm()) + " from the wrist, outside its reach of " +
                      text::num(std::abs(w.a1Mm - w.a2Mm)) + " to " + text::mm(w.a1Mm + w.a2Mm);
        return out;
    }
    if (theta3 < w.theta3MinRad || theta3 > w.theta3MaxRad) {
        out.reach = WristReach::Theta3Limit;
        out.message = "θ3 " + text::deg(theta3) + " is outside its range " + text::deg(w.theta3MinRad) + " to " +
                      text::deg(w.theta3MaxRad);
        return out;
    }
    const double sinAbs = std::sqrt(1 - dCos * dCos);
    for (int b = 0; b < 2; ++b) {
        const double theta4 = std::atan2(b == 0 ? sinAbs : -sinAbs, dCos);
        if (theta4 >= w.theta4MinRad && theta4 <= w.theta4MaxRad)
            out.branches[size_t(b)] = WristAngles{theta3, theta4};
    }
    if (!out.branches[0] && !out.branches[1]) {
        const double theta4 = std::atan2(sinAbs, dCos);
        out.reach = WristReach::Theta4Limit;
        out.message = "θ4 ±" + text::deg(theta4) + " is outside its range " + text::deg(w.theta4MinRad) + " to " +
                      text::deg(w.theta4MaxRad);
    }
    return out;
}

ReachCheck checkPose(const RobotProfile& profile, const Eigen::Vector3d& p) {
    return Kinematics(profile).check(p);
}

SegmentCheck checkSegment(const RobotProfile& profile, const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
    return Kinematics(profile).checkSegment(from, to);
}

} // namespace delta
