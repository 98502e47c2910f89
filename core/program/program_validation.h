// Validation of a Program against a RobotProfile: every move's whole straight segment must stay in the workspace.
#pragma once

#include "core/portable/delta_kinematics.h"
#include "core/profile/robot_profile.h"
#include "core/program/gcode_parser.h"
#include "core/program/program.h"

#include <string>
#include <vector>

namespace delta {

// One move that leaves the workspace: the first offending point along it and why.
struct MoveIssue {
    std::size_t stepIndex = 0;
    std::uint32_t line = 0; // source line of the move (0 for generated programs)
    Eigen::Vector3d fromMm{0, 0, 0}, toMm{0, 0, 0};
    Eigen::Vector3d firstBadPointMm{0, 0, 0};
    portable::Reach reach = portable::Reach::Ok;
    int column = -1;
    std::string message; // "line 12: move to (10, 200, 0): the segment leaves the workspace at 40 % (...): ..."
};

struct ProgramValidation {
    std::vector<MoveIssue> issues; // one per bad move, in program order
    std::size_t movesChecked = 0;
    bool ok() const { return issues.empty(); }
    std::string text() const; // one issue a line
};

// Checks the segment from each move's start (the previous target, the program's start, or the home
// position after a Home step) to its target, with every limit of the profile including the
// singularity margin. Gripper angles are checked to lie in 0..180 degrees, dwell times non-negative.
ProgramValidation validateProgram(const Program& program, const RobotProfile& profile);

// Where homing leaves the effector: G28 parks every runner `parkBelowTopMm` below its switch
// (docs/protocol.md, G28: 5 mm), i.e. drop = minDropMm + parkBelowTopMm on each column.
Eigen::Vector3d homePositionMm(const RobotProfile& profile, double parkBelowTopMm = 5.0);
// Parser options whose start and home positions are the profile's home.
GcodeOptions gcodeOptionsFor(const RobotProfile& profile);

} // namespace delta
