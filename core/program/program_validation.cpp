// Program validation: each move's straight segment through core/kinematics' exact segment check.
#include "core/program/program_validation.h"

#include "core/base/number_format.h"
#include "core/kinematics/kinematics.h"

#include <stdexcept>

namespace delta {

namespace {
std::string point(const Eigen::Vector3d& p) {
    return "(" + formatNumber(p.x()) + ", " + formatNumber(p.y()) + ", " + formatNumber(p.z()) + ")";
}
std::string linePrefix(const Step& s, std::size_t index) {
    return s.line ? "line " + std::to_string(s.line) + ": " : "step " + std::to_string(index + 1) + ": ";
}

// A problem of step `index`: its place and the message after the line prefix.
MoveIssue stepIssue(const Step& s, std::size_t index, const std::string& what) {
    MoveIssue issue;
    issue.stepIndex = index;
    issue.line = s.line;
    issue.message = linePrefix(s, index) + what;
    return issue;
}
} // namespace

std::string ProgramValidation::text() const {
    std::string s;
    for (const MoveIssue& i : issues)
        s += i.message + "\n";
    return s;
}

Eigen::Vector3d homePositionMm(const RobotProfile& profile, double parkBelowTopMm) {
    const Kinematics k(profile);
    const Drops top = Drops(profile.columns[0].minDropMm, profile.columns[1].minDropMm, profile.columns[2].minDropMm) +
                      Drops::Constant(parkBelowTopMm);
    const std::optional<Eigen::Vector3d> p = k.forward(top);
    if (!p)
        throw std::invalid_argument("profile '" + profile.name +
                                    "': the links cannot meet with every runner at the top");
    return *p;
}

GcodeOptions gcodeOptionsFor(const RobotProfile& profile) {
    GcodeOptions o;
    o.startMm = homePositionMm(profile);
    o.homeMm = o.startMm;
    return o;
}

ProgramValidation validateProgram(const Program& program, const RobotProfile& profile) {
    ProgramValidation out;
    const Kinematics k(profile);
    Eigen::Vector3d at = program.startMm;
    for (std::size_t i = 0; i < program.steps.size(); ++i) {
        const Step& s = program.steps[i];
        if (s.kind == StepKind::Home) {
            at = program.homeMm;
            continue;
        }
        if ((s.kind == StepKind::GripperClose || s.kind == StepKind::GripperOpen) &&
            !(s.angleDeg >= 0 && s.angleDeg <= 180)) {
            out.issues.push_back(stepIssue(s, i, "servo angle " + formatNumber(s.angleDeg) + " deg is outside 0..180"));
            continue;
        }
        if (s.kind == StepKind::Dwell && !(s.dwellS >= 0)) {
            out.issues.push_back(stepIssue(s, i, "dwell of " + formatNumber(s.dwellS) + " s is negative"));
            continue;
        }
        if (!s.isMove())
            continue;
        ++out.movesChecked;
        const SegmentCheck c = k.checkSegment(at, s.target);
        if (!c.ok) {
            MoveIssue issue =
                stepIssue(s, i, stepKindName(s.kind) + std::string(" to ") + point(s.target) + ": " + c.message);
            issue.fromMm = at;
            issue.toMm = s.target;
            issue.firstBadPointMm = c.point;
            issue.reach = c.reach;
            issue.column = c.column;
            out.issues.push_back(issue);
        }
        at = s.target;
    }
    return out;
}

} // namespace delta
