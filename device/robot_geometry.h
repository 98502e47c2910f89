// RobotGeometry: the connected robot's own geometry as its firmware reports it (a stock Marlin delta's M665, M666
// and M92 in its M503 report), as a profile, and whether it differs from the one loaded.
//
// The profile is built in core (core/profile/marlin_geometry.h); here the firmware's reply lines meet it. Our own
// firmware reports no geometry of its own: M665 C0..C2 there is what a host sent it (the profile), so it is
// refused with that reason rather than read back as if the robot had measured it.
#pragma once

#include "core/profile/marlin_geometry.h"
#include "core/profile/robot_profile.h"

#include <QString>
#include <QStringList>

#include <optional>

namespace delta::device {

struct FirmwareInfo;

struct RobotGeometry {
    std::optional<RobotProfile> profile; // set when the reply gave a whole, valid geometry
    std::optional<MarlinDelta> reported; // what the firmware said, as it said it
    double printableRadiusMm = 0;        // the radius the profile was built for (assumed unless given)
    bool printableRadiusAssumed = true;  // Marlin does not report it
    QString why;                         // when no profile: every problem, one a line ("M503:16: M665 R: ...")

    // One line for a person: "Marlin delta: rods 230 mm, radius 124 mm, height 250 mm, towers at 210°, 330°,
    // 90°, printable radius 90.8 mm (assumed: Marlin does not report it)".
    QString summary() const;
};

// From the firmware's M503 reply lines. firmwareName: M115's FIRMWARE_NAME (ours is refused, see above).
RobotGeometry robotGeometryFromReport(const QString& firmwareName, const QStringList& m503Lines,
                                      const MarlinAssumptions& assumptions = {});

// Whether two profiles describe different robots (any column's axis, link, height, travel, tilt or counts, the
// floor or the margin; the name is not compared).
bool geometryDiffers(const RobotProfile& a, const RobotProfile& b);

} // namespace delta::device
