// Measurement plan: grid candidates inside the workspace (with a margin), farthest-point sampling.
#include "core/calibration/measurement_plan.h"

#include "core/kinematics/kinematics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace delta {

std::vector<Eigen::Vector3d> measurementPlan(const RobotProfile& profile, const MeasurementPlanOptions& options) {
    std::vector<Eigen::Vector3d> out;
    if (options.count <= 0 || !(options.gridStepMm > 0) || !(options.marginMm >= 0))
        return out;
    const Kinematics kin(profile);
    double reachXY = 0;
    for (const ColumnProfile& c : profile.columns)
        reachXY = std::max(reachXY, std::hypot(c.axisXMm, c.axisYMm) + c.linkMm);
    const double zLow = std::max(options.minZMm, profile.minZMm);
    const double step = options.gridStepMm;
    const Eigen::Vector3d offsets[] = {{0, 0, 0},
                                       {options.marginMm, 0, 0},
                                       {-options.marginMm, 0, 0},
                                       {0, options.marginMm, 0},
                                       {0, -options.marginMm, 0},
                                       {0, 0, options.marginMm},
                                       {0, 0, -options.marginMm}};
    std::vector<Eigen::Vector3d> candidates;
    const int nXY = int(std::floor(reachXY / step));
    for (double z = zLow; z <= options.maxZMm + 1e-9; z += step)
        for (int ix = -nXY; ix <= nXY; ++ix)
            for (int iy = -nXY; iy <= nXY; ++iy) {
                const Eigen::Vector3d p(ix * step, iy * step, z);
                bool ok = true;
                for (const Eigen::Vector3d& o : offsets)
                    if (kin.check(p + o).reach != Reach::Ok) {
                        ok = false;
                        break;
                    }
                if (ok)
                    candidates.push_back(p);
            }
    if (candidates.empty())
        return out;

    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& p : candidates)
        centroid += p;
    centroid /= double(candidates.size());

    // Distance of each candidate to the nearest chosen point (to the centroid before the first).
    std::vector<double> nearest(candidates.size());
    for (size_t i = 0; i < candidates.size(); ++i)
        nearest[i] = (candidates[i] - centroid).norm();
    while (int(out.size()) < options.count) {
        const size_t best = size_t(std::max_element(nearest.begin(), nearest.end()) - nearest.begin());
        if (!(nearest[best] > 0))
            break; // every candidate already chosen
        out.push_back(candidates[best]);
        for (size_t i = 0; i < candidates.size(); ++i)
            nearest[i] = std::min(nearest[i], (candidates[i] - candidates[best]).norm());
    }

    // Visiting order: from the highest point (nearest the home position at the top), each time
    // to the nearest point not yet visited; the runners travel far less than in selection order.
    std::vector<Eigen::Vector3d> tour;
    std::vector<bool> used(out.size(), false);
    size_t at =
        size_t(std::max_element(out.begin(), out.end(),
                                [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return a.z() < b.z(); }) -
               out.begin());
    for (size_t k = 0; k < out.size(); ++k) {
        used[at] = true;
        tour.push_back(out[at]);
        double best = std::numeric_limits<double>::infinity();
        for (size_t i = 0; i < out.size(); ++i)
            if (!used[i] && (out[i] - out[at]).norm() < best) {
                best = (out[i] - out[at]).norm();
                at = i;
            }
    }
    return tour;
}

} // namespace delta
