// The plant's true geometry as a profile: one mapping from plant::Params, one reader (plant::loadParams).
#include "core/calibration/true_geometry.h"

#include <set>

namespace delta {

RobotProfile profileWithTrueGeometry(const RobotProfile& nominal, const plant::Params& plant) {
    RobotProfile truth = nominal;
    for (int c = 0; c < kColumnCount; ++c) {
        const portable::Column<double>& g = plant.geometry.column[c];
        ColumnProfile& col = truth.columns[c];
        col.axisXMm = g.axisX;
        col.axisYMm = g.axisY;
        col.heightMm = g.heightMm;
        col.linkMm = g.linkMm;
        col.effectorOffsetXMm = g.effectorOffsetX;
        col.effectorOffsetYMm = g.effectorOffsetY;
        const plant::ColumnParams& p = plant.column[c];
        if (p.encoderPulleyCircumferenceMm > 0 && p.encoderCountsPerRev > 0)
            col.countsPerMm = p.encoderCountsPerRev / p.encoderPulleyCircumferenceMm;
    }
    return truth;
}

std::optional<RobotProfile> loadTrueGeometry(const std::string& path, const RobotProfile& nominal, Error* error) {
    plant::Params params = plant::Params::thesisPrototype();
    std::set<std::string> keys;
    if (const auto err = plant::loadParams(path, params, false, &keys)) {
        *error = *err;
        return std::nullopt;
    }
    for (int c = 0; c < kColumnCount; ++c)
        for (const char* field : {"axisXMm", "axisYMm", "heightMm", "linkMm"}) {
            const std::string key = std::string(kColumnNames[c]) + "." + field;
            if (!keys.count(key)) {
                *error = {path, 0, 0, key,
                          "missing (a true-geometry file sets every column's axisXMm, axisYMm, heightMm and linkMm)"};
                return std::nullopt;
            }
        }
    return profileWithTrueGeometry(nominal, params);
}

} // namespace delta
