// Measurement plan for calibration: a few well-spread effector positions that stay inside the workspace.
#pragma once

#include "core/profile/robot_profile.h"

#include <Eigen/Core>

#include <vector>

namespace delta {

struct MeasurementPlanOptions {
    int count = 15;         // points wanted (a fit of 12 parameters needs at least 5)
    double marginMm = 8;    // every point stays reachable if the true geometry is this far off
    double gridStepMm = 20; // candidate spacing in X, Y and Z
    double minZMm = 40;     // the Z band the points are taken from (clipped to the workspace)
    double maxZMm = 200;
};

// Candidates on a grid that pass every limit of the profile (checkPose) at the point and at
// ±marginMm along each axis; then farthest-point sampling (each new point is the candidate
// farthest from those already chosen, starting with the one farthest from the candidates'
// centroid), which spreads the points to the edges of the region where the fit learns most.
// Returned in visiting order: from the highest point, nearest neighbour next. Deterministic.
// Fewer than `count` points when the region has fewer candidates.
std::vector<Eigen::Vector3d> measurementPlan(const RobotProfile& profile, const MeasurementPlanOptions& options = {});

} // namespace delta
