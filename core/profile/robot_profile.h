// RobotProfile: the value type describing one robot (geometry, encoders, limits, optional wrist), with JSON load/save
// and validation.
#pragma once

#include "core/base/error.h"
#include "core/portable/delta_kinematics.h"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace delta {

inline constexpr int kColumnCount = portable::kColumns;
inline constexpr const char* kColumnNames[kColumnCount] = {"A", "B", "C"};

// One column of the robot [mm, rad].
struct ColumnProfile {
    double axisXMm = 0; // column axis on the bed
    double axisYMm = 0;
    double heightMm = 520;        // H: bed to top platform (zero of the runner drop)
    double linkMm = 230;          // link length, joint centre to joint centre
    double effectorOffsetXMm = 0; // effector joint relative to the effector centre (thesis: 0)
    double effectorOffsetYMm = 0;
    double minDropMm = 0; // runner travel below the top platform
    double maxDropMm = 400;
    double countsPerMm = 10000.0 / 163.0;   // encoder counts per mm of runner travel (thesis eq. 6.1)
    int direction = 1;                      // +1 or −1: motor/encoder polarity of this column
    double minTiltRad = 0;                  // ball joint limits, link angle from vertical
    double maxTiltRad = 1.3089969389957472; // 75°

    bool operator==(const ColumnProfile&) const = default;
};

// The optional two-link wrist on the effector (thesis §5.3, Fig. 5.5–5.7).
struct WristProfile {
    double a1Mm = 40;
    double a2Mm = 30;
    double theta3MinRad = -3.141592653589793;
    double theta3MaxRad = 3.141592653589793;
    double theta4MinRad = -1.5707963267948966;
    double theta4MaxRad = 1.5707963267948966;

    bool operator==(const WristProfile&) const = default;
};

struct RobotProfile {
    static constexpr int kSchemaVersion = 1;

    std::string name = "unnamed";
    std::array<ColumnProfile, kColumnCount> columns{};
    double minZMm = 0;                                 // lowest effector Z: the bed
    double singularityMarginRad = 0.17453292519943295; // 10°: links stay this far from horizontal
    std::optional<WristProfile> wrist;

    bool operator==(const RobotProfile&) const = default;

    // The thesis prototype (thesis §7.1): A H 520 at (0, 150), B H 520 at (135, −80),
    // C H 510 at (−130, −86), links 230 mm, 10000 counts per 163 mm.
    static RobotProfile thesisPrototype();

    // The kinematic part, for the portable solvers.
    template <typename T> portable::Geometry<T> geometry() const {
        portable::Geometry<T> g{};
        for (int i = 0; i < kColumnCount; ++i) {
            const ColumnProfile& c = columns[i];
            g.column[i] = {T(c.axisXMm),           T(c.axisYMm),           T(c.heightMm),  T(c.linkMm),
                           T(c.effectorOffsetXMm), T(c.effectorOffsetYMm), T(c.minDropMm), T(c.maxDropMm),
                           T(c.minTiltRad),        T(c.maxTiltRad)};
        }
        g.minZMm = T(minZMm);
        g.singularityMarginRad = T(singularityMarginRad);
        return g;
    }
};

// Every problem with the profile's values (empty: valid). Each names the field by its JSON path
// ("columns.C.linkMm"), or the column ("columns.A") or nothing when it concerns several fields; the file is empty.
std::vector<Error> validate(const RobotProfile& profile);

// Result of loading: the profile, or every error found. A profile is returned only when the file
// parsed, had every required field with the right type and unit, and validated.
struct ProfileLoad {
    std::optional<RobotProfile> profile;
    std::vector<Error> errors; // each with the file (the source name), the field or the line and column
};

ProfileLoad loadProfileFromJson(const std::string& text, const std::string& sourceName = "<text>");
ProfileLoad loadProfileFile(const std::string& path);
std::string profileToJson(const RobotProfile& profile);
// Writes atomically (temporary file, then rename). Returns an error message, or empty on success.
std::string saveProfileFile(const RobotProfile& profile, const std::string& path);

// The default profile shipped in resources/profiles/thesis-prototype.json. Looked up, in order,
// in <executable dir>/../share/deltastudio/profiles (the installed layout) and in the source
// tree's resources/profiles (DELTA_RESOURCE_DIR). Empty if neither exists.
std::string defaultProfilePath();

} // namespace delta
