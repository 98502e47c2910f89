// Geometry calibration: fit a profile's columns to measured effector positions by Levenberg–Marquardt.
#pragma once

#include "core/profile/robot_profile.h"

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace delta {

// What can be fitted, per column; the user picks which kinds (applied to all three columns).
enum class CalibParam { AxisX = 0, AxisY, Height, Link, CountsPerMm };
inline constexpr int kCalibParamKinds = 5;
const char* calibParamName(CalibParam p); // the profile's JSON key: "axisXMm", ...
// The profile value a parameter names in one column (e.g. its linkMm).
double& calibParamValue(ColumnProfile& column, CalibParam p);
double calibParamValue(const ColumnProfile& column, CalibParam p);

// One measurement: the runner counts the robot held, and where the effector was measured [mm].
struct CalibrationPoint {
    std::array<double, kColumnCount> counts{};
    Eigen::Vector3d measured = Eigen::Vector3d::Zero();
};

struct CalibrationOptions {
    std::array<bool, kCalibParamKinds> fit = {true, true, true, true, false};
    int maxIterations = 200;
    // Largest accepted condition number of the column-scaled Jacobian (ratio of its largest to
    // smallest singular value). Above it, some parameters cannot be told apart from the points.
    double maxCondition = 1e6;
};

struct ParameterEstimate {
    int column = 0;
    CalibParam param = CalibParam::AxisX;
    double before = 0, after = 0;
    double sigma = 0; // one standard deviation, from the residual variance and (JᵀJ)⁻¹
};

struct CalibrationResult {
    bool accepted = false;
    std::string refusal;                    // why the fit is not applied (empty when accepted)
    RobotProfile profile;                   // the fitted profile (the nominal one when refused before fitting)
    double rmsBeforeMm = 0, rmsAfterMm = 0; // RMS of the 3D position residual
    double condition = 0;
    int iterations = 0;
    std::vector<ParameterEstimate> parameters;
};

// Predicted effector position for the given counts on a profile; false where FK has no solution.
bool predictPosition(const RobotProfile& profile, const std::array<double, kColumnCount>& counts,
                     Eigen::Vector3d& position);

CalibrationResult calibrate(const RobotProfile& nominal, const std::vector<CalibrationPoint>& points,
                            const CalibrationOptions& options = {});

// Where a calibrated profile is saved: beside the original, "<stem>.calibrated.json".
std::string calibratedProfilePath(const std::string& originalPath);

} // namespace delta
