// Accuracy test of thesis §7.1: per-column set-point error (eq. 7.1) and per-axis mean square error (eq. 7.2).
#pragma once

#include "core/profile/robot_profile.h"

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace delta {

// One target of an accuracy run: where the robot was sent, the set points it was given, the
// runner counts it reached, and where the effector was measured to be [mm, counts].
struct AccuracySample {
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    std::array<double, kColumnCount> setPointCounts{};
    std::array<double, kColumnCount> reachedCounts{};
    Eigen::Vector3d measured = Eigen::Vector3d::Zero();
};

struct AccuracyRow {
    std::array<double, kColumnCount> columnErrorPercent{}; // eq. 7.1, signed
    Eigen::Vector3d error = Eigen::Vector3d::Zero();       // measured − target: Ex, Ey, Ez [mm]
};

struct AccuracyReport {
    std::vector<AccuracyRow> rows;
    Eigen::Vector3d meanSquareMm2 = Eigen::Vector3d::Zero(); // eq. 7.2 per axis: Sx, Sy, Sz [mm²]
    double rmsMm = 0;                                        // RMS of the 3D error [mm]
};

// Eq. 7.1: (calculated set point − reached position) / calculated set point × 100 %.
double setPointErrorPercent(double setPointCounts, double reachedCounts);

AccuracyReport accuracyReport(const std::vector<AccuracySample>& samples);

// The default target list. The thesis gives (0, 0, 100 mm) in its text and five measured
// positions only in figures 7.3–7.7; the other four here are spread over the effective XY region
// of the prototype at two heights.
std::vector<Eigen::Vector3d> defaultAccuracyTargets();

// Plain-text table of a report, for deltactl and logs.
std::string formatAccuracyReport(const std::vector<AccuracySample>& samples, const AccuracyReport& report);

} // namespace delta
