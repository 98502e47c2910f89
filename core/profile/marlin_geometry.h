// The geometry a stock Marlin 2.x delta reports (M665, M666, M92 of its M503) and our column-layout profile built from
// it.
//
// Marlin's delta (Marlin/src/module/delta.cpp, read for these conventions): tower A at 210°, B at 330°, C at 90°
// (degrees from +X, counter-clockwise seen from above), each turned by its M665 X/Y/Z angle trim, all at the M665 R
// radius; the diagonal rod of tower i is M665 L plus its A/B/C trim; a carriage sits at z + sqrt(rod² − r²) above the
// bed for an effector at z, r being the effector's horizontal distance from that tower. After G28 each carriage has
// gone back down from its switch by |M666 X/Y/Z| (the adjustment is ≤ 0: below the switch) and Marlin calls that pose
// the effector at (0, 0, H). Stepper counts (M114's "Count A: B: C:") are carriage heights above the bed in steps
// (M92 X/Y/Z steps per mm).
#pragma once

#include "core/base/error.h"
#include "core/profile/robot_profile.h"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace delta {

// What the firmware reported, as it reported it [mm, degrees, steps per mm].
struct MarlinDelta {
    double rodMm = 0;                     // M665 L: diagonal rod, joint centre to joint centre
    double radiusMm = 0;                  // M665 R: tower to effector centre, horizontally, rods bridging it
    double heightMm = 0;                  // M665 H: effector Z after homing
    std::array<double, 3> angleTrimDeg{}; // M665 X Y Z: tower A, B, C angle trims
    std::array<double, 3> rodTrimMm{};    // M665 A B C: tower A, B, C rod trims
    std::array<double, 3> endstopAdjMm{}; // M666 X Y Z: each ≤ 0, the carriage's home below its switch
    std::array<double, 3> stepsPerMm{};   // M92 X Y Z: carriage steps per mm
    bool operator==(const MarlinDelta&) const = default;
};

// What our profile needs and Marlin does not report, chosen here (see marlin_geometry.cpp for each reason).
struct MarlinAssumptions {
    // Marlin's printable radius (DELTA_PRINTABLE_RADIUS) is compiled in and not in M503. Unset: (√3 − 1)·R.
    std::optional<double> printableRadiusMm;
};

// A tower's position on the bed [mm].
struct TowerXY {
    double xMm = 0, yMm = 0;
};

// Tower positions as Marlin computes them: angle 210°/330°/90° plus the trim, at radius R.
std::array<TowerXY, 3> marlinTowers(const MarlinDelta& d);
// Carriage height above the bed after G28 for tower i: H + sqrt(rod_i² − R²).
double marlinHomeCarriageMm(const MarlinDelta& d, int tower);
// The printable radius the profile is built for: the assumption's, or (√3 − 1)·R.
double marlinPrintableRadiusMm(const MarlinDelta& d, const MarlinAssumptions& a = {});

// Reads M665, M666 and M92 from reply lines (an M503 report, with or without Marlin's "echo:" prefix and
// "; ..." comments; other lines are skipped). Each of the three is required once, with every geometry field:
// M665 L R H X Y Z A B C (S and B, segments and calibration radius, are allowed and not used), M666 X Y Z, M92 X Y Z.
// An error names the line (1-based in `lines`; 0 for a missing command), the field ("M665 R") and why.
struct MarlinDeltaRead {
    std::optional<MarlinDelta> delta;
    std::vector<Error> errors; // empty when delta is set
};
MarlinDeltaRead readMarlinDelta(const std::vector<std::string>& lines, const std::string& source = "M503");

// The column-layout profile of that geometry: column A, B, C = Marlin's towers A, B, C (X, Y, Z steppers) at their
// positions, heightMm the home carriage height (drop 0 = where G28 leaves the carriage), countsPerMm = M92. Not
// validated here: profileFromMarlin() below does that.
RobotProfile marlinProfile(const MarlinDelta& d, const MarlinAssumptions& a = {});

// Lines to a validated profile, or every error (then no profile).
struct MarlinProfileRead {
    std::optional<RobotProfile> profile;
    std::optional<MarlinDelta> delta;
    std::vector<Error> errors;
};
MarlinProfileRead profileFromMarlin(const std::vector<std::string>& lines, const MarlinAssumptions& a = {},
                                    const std::string& source = "M503");

// Marlin's stepper counts of a carriage drop of our profile and back: count = (heightMm − drop) × steps per mm.
double marlinCountFromDrop(const RobotProfile& p, int column, double dropMm);
double marlinDropFromCount(const RobotProfile& p, int column, double count);

} // namespace delta
