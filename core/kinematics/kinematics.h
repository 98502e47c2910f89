// Host kinematics (Eigen): IK to drops and encoder counts, FK, reachability with reasons, Jacobian, segment check,
// wrist IK.
//
// Built on core/portable/delta_kinematics.h (the firmware's solvers), so host and firmware compute
// the same numbers. Positions are effector centres in the bed frame [mm]; drops are runner
// distances below the top platform [mm], one per column (A, B, C).
#pragma once

#include "core/profile/robot_profile.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

namespace delta {

using Reach = portable::Reach;
using Drops = Eigen::Vector3d;                                // runner drops A, B, C [mm]
using EncoderCounts = std::array<std::int32_t, kColumnCount>; // encoder counts A, B, C (0 at the top)

// The outcome of a reachability check of one pose.
struct ReachCheck {
    Reach reach = Reach::Ok;
    int column = -1; // 0..2 for column reasons, −1 otherwise
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
    Drops drops = Drops::Constant(std::numeric_limits<double>::quiet_NaN()); // NaN where the link cannot reach
    std::string message; // for a user: "column B: ..." (empty when reachable)

    bool ok() const { return reach == Reach::Ok; }
};

// A straight segment checked along its whole length.
struct SegmentCheck {
    bool ok = true;
    double t = 1; // parameter in [0, 1] of the first point where the segment leaves the workspace
    Eigen::Vector3d point = Eigen::Vector3d::Zero(); // from + t (to − from)
    Reach reach = Reach::Ok;                         // why the poses just past `point` are refused
    int column = -1;
    std::string message; // "segment leaves the workspace at 37.5 % (x, y, z): column B: ..."
};

// The wrist of thesis §5.3: θ3 (yaw about the vertical) and θ4 (pitch), one elbow branch.
struct WristAngles {
    double theta3Rad = 0;
    double theta4Rad = 0;
};

enum class WristReach : std::uint8_t { Ok, NoWrist, OutOfReach, Theta3Limit, Theta4Limit };

struct WristSolution {
    WristReach reach = WristReach::Ok;
    std::array<std::optional<WristAngles>, 2>
        branches; // [0]: +sqrt branch of eq. 5.12, [1]: −sqrt; set when within limits
    std::string message;
};

class Kinematics {
public:
    explicit Kinematics(const RobotProfile& profile);

    const RobotProfile& profile() const { return profile_; }
    const portable::Geometry<double>& geometry() const { return geometry_; }

    // IK: runner drops for an effector position; nullopt where a link cannot reach (no limits
    // applied: see check()).
    // Inline: the scalar IK is a hot call (bench_kinematics, ≤ 5 ns target).
    std::optional<Drops> inverse(const Eigen::Vector3d& p) const {
        double d[kColumnCount];
        if (!portable::inverse(geometry_, p.x(), p.y(), p.z(), d))
            return std::nullopt;
        return Drops(d[0], d[1], d[2]);
    }
    // IK to encoder counts: counts = drop × countsPerMm, rounded to the nearest count.
    std::optional<EncoderCounts> inverseCounts(const Eigen::Vector3d& p) const;
    // FK: effector position from drops or counts; nullopt where the links cannot meet.
    std::optional<Eigen::Vector3d> forward(const Drops& drops) const;
    std::optional<Eigen::Vector3d> forwardCounts(const EncoderCounts& counts) const;
    Drops countsToDrops(const EncoderCounts& counts) const;

    // Every limit of the profile: link reach, runner travel, joint tilt, singularity margin, bed.
    ReachCheck check(const Eigen::Vector3d& p) const;

    // d(drops)/d(position): runner drop rates = J · effector velocity. nullopt where a link
    // cannot reach or is horizontal.
    std::optional<Eigen::Matrix3d> jacobian(const Eigen::Vector3d& p) const;
    // Ratio of J's largest to smallest singular value (1 = isotropic); +inf where J is undefined
    // or singular.
    double conditionNumber(const Eigen::Vector3d& p) const;

    // The straight segment from → to, exactly: every limit along a line is a quadratic (or
    // linear) condition in the segment parameter, so the segment is cut at the roots and each
    // piece is checked once at its middle.
    SegmentCheck checkSegment(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;

    // Wrist IK (thesis eq. 5.11–5.12) for the tool point relative to the wrist base on the effector.
    WristSolution wristInverse(const Eigen::Vector3d& tool) const;

private:
    RobotProfile profile_;
    portable::Geometry<double> geometry_;
    portable::ForwardSolver<double> forward_;
};

// One-shot forms for callers holding only a profile.
ReachCheck checkPose(const RobotProfile& profile, const Eigen::Vector3d& p);
SegmentCheck checkSegment(const RobotProfile& profile, const Eigen::Vector3d& from, const Eigen::Vector3d& to);

// Short name of a reason ("link cannot reach") and the full message for one pose.
std::string describeReach(const RobotProfile& profile, const Eigen::Vector3d& p, Reach reach, int column);

} // namespace delta
