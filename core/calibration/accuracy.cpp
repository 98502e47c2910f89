// Accuracy report arithmetic (thesis eq. 7.1 and 7.2).
#include "core/calibration/accuracy.h"

#include <cmath>
#include <cstdio>

namespace delta {

double setPointErrorPercent(double setPointCounts, double reachedCounts) {
    if (setPointCounts == 0)
        return 0;
    return (setPointCounts - reachedCounts) / setPointCounts * 100.0;
}

AccuracyReport accuracyReport(const std::vector<AccuracySample>& samples) {
    AccuracyReport report;
    double sum3d = 0;
    for (const AccuracySample& s : samples) {
        AccuracyRow row;
        for (int c = 0; c < kColumnCount; ++c)
            row.columnErrorPercent[c] = setPointErrorPercent(s.setPointCounts[c], s.reachedCounts[c]);
        row.error = s.measured - s.target;
        report.meanSquareMm2 += row.error.cwiseProduct(row.error);
        sum3d += row.error.squaredNorm();
        report.rows.push_back(row);
    }
    if (!samples.empty()) {
        const double n = double(samples.size());
        report.meanSquareMm2 /= n;
        report.rmsMm = std::sqrt(sum3d / n);
    }
    return report;
}

std::vector<Eigen::Vector3d> defaultAccuracyTargets() {
    return {{0, 0, 100}, {30, 30, 100}, {-30, 20, 80}, {20, -30, 120}, {-25, -25, 60}};
}

std::string formatAccuracyReport(const std::vector<AccuracySample>& samples, const AccuracyReport& report) {
    std::string out;
    char line[256];
    std::snprintf(line, sizeof line, "%-26s %8s %8s %8s %8s %8s %8s\n", "target (mm)", "A err%", "B err%", "C err%",
                  "Ex mm", "Ey mm", "Ez mm");
    out += line;
    for (size_t i = 0; i < samples.size() && i < report.rows.size(); ++i) {
        const Eigen::Vector3d& t = samples[i].target;
        const AccuracyRow& r = report.rows[i];
        char target[64];
        std::snprintf(target, sizeof target, "(%.1f, %.1f, %.1f)", t.x(), t.y(), t.z());
        std::snprintf(line, sizeof line, "%-26s %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f\n", target, r.columnErrorPercent[0],
                      r.columnErrorPercent[1], r.columnErrorPercent[2], r.error.x(), r.error.y(), r.error.z());
        out += line;
    }
    std::snprintf(line, sizeof line, "mean square (eq. 7.2): Sx %.5f  Sy %.5f  Sz %.5f mm²   RMS %.4f mm\n",
                  report.meanSquareMm2.x(), report.meanSquareMm2.y(), report.meanSquareMm2.z(), report.rmsMm);
    out += line;
    return out;
}

} // namespace delta
