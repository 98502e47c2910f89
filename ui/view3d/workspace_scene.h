// WorkspaceScene: the VTK scene of the 3D view (bed, columns, runners, links, effector, toolpath, workspace layers,
// camera presets).
//
// A plain class on a vtkRenderer: no widget, no event loop, so tests drive it directly. The robot
// is placed from a state (runner drops or encoder counts) through the profile's forward
// kinematics; every actor transform follows from that one state. The toolpath is one vtkPolyData
// with one line cell per move and a per-cell colour array (drawing/travel), uploaded once per
// program; done/pending is a shader uniform (segments before it are done), so progress never
// touches the data. One small actor shows the current segment.
//
// Level of detail: while the camera moves, the toolpath is drawn from a decimated copy (runs of
// connected segments of one kind simplified by Douglas-Peucker within a tolerance of 1/1000 of
// the path's size, at most 256 segments per run; of retraced ones only the last is kept, which
// the full path draws over the others anyway; built at the first interactive frame) and when
// it is still, from the full path. "Moving" is VTK's update-rate convention: the render window's
// desired update rate above 1 frame/s (VtkWidget::setInteracting sets it during mouse drags and
// wheel zooms; a still frame follows). The decimated copy has its own done uniform (the number of
// its segments wholly done) and a one-segment overlay in the done colour along the done part of
// the decimated segment in progress, so done/pending match the full path (to the tolerance); the
// current-segment highlight is the same actor in both.
//
// The parts live in their own files: RobotActors (robot_actors.h), WorkspaceLayers
// (workspace_layers.h), ToolpathActor (toolpath_actor.h) over the VTK-free ToolpathLod
// (toolpath_lod.h); this class composes them and owns the camera.
#pragma once

#include "core/kinematics/kinematics.h"
#include "core/profile/robot_profile.h"
#include "ui/view3d/toolpath_lod.h" // SegmentKind

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

class vtkRenderer;

namespace delta {
struct Program;
}

namespace delta::ui {

using Rgb = std::array<std::uint8_t, 3>;

// Colours of the scene, public so that tests and the legend use the same values.
namespace sceneColors {
inline constexpr Rgb background{245, 246, 248};
inline constexpr Rgb effector{214, 40, 40};
inline constexpr Rgb runner{40, 90, 170};
inline constexpr Rgb column{150, 154, 160};
inline constexpr Rgb link{60, 60, 66};
inline constexpr Rgb bed{222, 214, 196};
inline constexpr Rgb drawDone{20, 80, 200};
inline constexpr Rgb drawPending{160, 180, 215};
inline constexpr Rgb travelDone{235, 120, 20};
inline constexpr Rgb travelPending{245, 205, 160};
inline constexpr Rgb currentSegment{230, 0, 190};
} // namespace sceneColors

class WorkspaceScene {
public:
    // Adds the scene's actors to `renderer` (which must outlive the scene).
    WorkspaceScene(vtkRenderer* renderer, const RobotProfile& profile);
    ~WorkspaceScene();
    WorkspaceScene(const WorkspaceScene&) = delete;
    WorkspaceScene& operator=(const WorkspaceScene&) = delete;

    // ---- robot ---------------------------------------------------------------------------------
    // Rebuilds the fixed parts (bed, columns, top frame) and places the robot at its home pose.
    void setProfile(const RobotProfile& profile);
    const RobotProfile& profile() const;

    // Places the robot from runner drops [mm] / encoder counts through FK. Returns false and
    // changes nothing where the links cannot meet.
    bool setDrops(const Drops& drops);
    bool setCounts(const EncoderCounts& counts);
    // Places the robot from an effector position through IK; false (nothing changed) where a link
    // cannot reach.
    bool setEffectorPosition(const Eigen::Vector3d& positionMm);

    const Drops& drops() const;
    const Eigen::Vector3d& effectorPosition() const;

    // ---- toolpath ------------------------------------------------------------------------------
    // One segment per move step of the program, from where the effector is before the step to
    // its target. A segment is drawing when it is a feed move (not G0) with the pen down (or, in
    // programs without pen steps, any feed move); rapid moves and pen up/down moves are travel.
    void setProgram(const Program& program);
    void clearProgram();
    void setToolpathVisible(bool visible);
    // Steps [0, stepsDone) are done; the segment of step stepsDone (if a move) is highlighted.
    void setProgress(std::size_t stepsDone);
    std::size_t segmentCount() const;
    SegmentKind segmentKind(std::size_t segment) const;
    Rgb segmentColor(std::size_t segment) const;
    // The highlighted segment, if any.
    std::optional<std::size_t> currentSegment() const;

    // ---- level of detail (see the top of this file) --------------------------------------------
    // On by default; off: the full path also while the camera moves.
    void setLevelOfDetailEnabled(bool enabled);
    bool levelOfDetailEnabled() const;
    // Which toolpath the last rendered frame drew.
    enum class PathDrawn { None, Full, Decimated };
    PathDrawn lastPathDrawn() const;
    // Builds the decimated path now if it is not built for the current program (otherwise the
    // first interactive frame does). Its segment count, 0 without a program; it is not used (the
    // full path is drawn) when it would not be under half the full path's segments.
    std::size_t buildLevelOfDetail();
    bool levelOfDetailUseful() const;
    double levelOfDetailToleranceMm() const;
    double levelOfDetailBuildMs() const; // of the last build
    // For tests, from the decimated path's own data (its cells, their colours, its done uniform,
    // the overlay): which decimated segment draws `segment` (a later one where it is retraced),
    // its end points, and the colour the decimated frame draws `segment`'s place in.
    std::size_t lodSegmentOf(std::size_t segment) const;
    std::pair<Eigen::Vector3d, Eigen::Vector3d> lodSegmentEnds(std::size_t lodSegment) const;
    Rgb lodDrawnColor(std::size_t segment) const;
    // The original path's vertices of a segment (start, end).
    std::pair<Eigen::Vector3d, Eigen::Vector3d> segmentEnds(std::size_t segment) const;

    // ---- layers --------------------------------------------------------------------------------
    // The reachable volume's boundary (core's computeWorkspace at `resolutionMm`) as a translucent
    // surface, its vertices tinted by the Jacobian condition number. Computed when first shown.
    void setWorkspaceVisible(bool visible, double resolutionMm = 5.0);
    bool workspaceVisible() const;
    std::size_t workspaceTriangleCount() const;
    double workspaceVolumeMm3() const;
    // XY region at the effector's current Z: its outline from core's workspaceSlice, and a grid of
    // reachable cells (Kinematics::check) tinted by the Jacobian condition number.
    void setXyRegionVisible(bool visible);
    bool xyRegionVisible() const;
    // Reachable cells of the last XY slice, and its Z.
    std::size_t xyRegionCellCount() const;
    double xyRegionZMm() const;
    double xyRegionAreaMm2() const; // of core's slice polygons
    // Tint for a condition number: green (well conditioned) to red (near-singular).
    static Rgb conditionColor(double conditionNumber);

    // ---- camera --------------------------------------------------------------------------------
    enum class View { Iso, Top, Front };
    void setView(View view);
    // Fits the robot into the view, keeping the view direction.
    void resetCamera();

    // ---- introspection (plain values, for tests and the panel) ---------------------------------
    enum class Part { Effector, Runner, Column, Link };
    // The actor's full 4×4 transform (row-major).
    std::array<double, 16> actorMatrix(Part part, int column = 0, int index = 0) const;
    // Where a link's two joints are, from its actor transform (the unit cylinder's axis ends).
    struct LinkEnds {
        Eigen::Vector3d top, bottom;
    };
    LinkEnds linkEnds(int column, int index) const;
    // Pixel (x right, y down) where a world point projects in a viewport of the renderer's
    // current size; nullopt when behind the camera.
    std::optional<Eigen::Vector2d> projectToPixel(const Eigen::Vector3d& worldMm) const;

    // Distance between the two links of a pair, and the effector disc radius [mm].
    static constexpr double kLinkPairSpacingMm = 40.0;
    static constexpr double kEffectorRadiusMm = 32.0;

private:
    struct Impl;
    std::unique_ptr<Impl> d;
};

} // namespace delta::ui
