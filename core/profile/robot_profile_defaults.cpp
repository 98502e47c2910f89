// The thesis prototype as the built-in default profile.
#include "core/profile/robot_profile.h"

namespace delta {

RobotProfile RobotProfile::thesisPrototype() {
    RobotProfile p;
    p.name = "Thesis prototype (AIT 2015)";
    const double axes[kColumnCount][2] = {{0, 150}, {135, -80}, {-130, -86}};
    const double heights[kColumnCount] = {520, 520, 510};
    for (int i = 0; i < kColumnCount; ++i) {
        ColumnProfile& c = p.columns[i];
        c.axisXMm = axes[i][0];
        c.axisYMm = axes[i][1];
        c.heightMm = heights[i];
        c.linkMm = 230;
        c.countsPerMm = 10000.0 / 163.0;
        c.minDropMm = 0;
        c.maxDropMm = 420;
    }
    return p;
}

} // namespace delta
