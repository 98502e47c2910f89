// WorkspaceLayers: the 3D scene's workspace layers: the reachable volume's boundary (core's
// computeWorkspace) as a translucent surface, and the XY region at a height (a grid of reachable
// cells and core's workspaceSlice outline), both tinted by the Jacobian condition number.
#pragma once

#include "core/kinematics/kinematics.h"
#include "core/profile/robot_profile.h"
#include "ui/view3d/scene_actors.h"

#include <array>
#include <cstddef>
#include <limits>

class vtkActor;
class vtkPolyData;
class vtkRenderer;

namespace delta::ui {

class WorkspaceLayers : ScenePart {
public:
    // Adds the (hidden) actors to `renderer` (which must outlive them); the destructor removes them.
    explicit WorkspaceLayers(vtkRenderer* renderer);
    ~WorkspaceLayers();

    // ---- reachable volume ----
    void setVolumeVisible(bool visible, double resolutionMm, const RobotProfile& profile, const Kinematics& kin);
    bool volumeVisible() const;
    // After a profile change: rebuilt at once if shown, else when next shown.
    void profileChanged(const RobotProfile& profile, const Kinematics& kin);
    std::size_t volumeTriangles() const { return volumeTriangles_; }
    double volumeMm3() const { return volumeMm3_; }

    // ---- XY region ----
    // `zMm` is the effector's height; the slice is rebuilt when it moved by 1 mm or more.
    void setXyVisible(bool visible, double zMm, const RobotProfile& profile, const Kinematics& kin,
                      const std::array<double, 4>& bedBounds);
    void followHeight(double zMm, const RobotProfile& profile, const Kinematics& kin,
                      const std::array<double, 4>& bedBounds);
    void forgetXy() { xyZ_ = std::numeric_limits<double>::quiet_NaN(); }
    bool xyVisible() const { return xyVisible_; }
    std::size_t xyCells() const { return xyCells_; }
    double xyZMm() const { return xyZ_; }
    double xyAreaMm2() const { return xyAreaMm2_; }

private:
    void rebuildVolume(double resolutionMm, const RobotProfile& profile, const Kinematics& kin);
    void rebuildXy(double zMm, const RobotProfile& profile, const Kinematics& kin,
                   const std::array<double, 4>& bedBounds);
    void rebuildXyOutline(double zMm, const RobotProfile& profile);

    Ptr<vtkPolyData> volume_;
    Ptr<vtkActor> volumeActor_;
    double volumeResolution_ = 0;
    double volumeMm3_ = 0;
    std::size_t volumeTriangles_ = 0;

    Ptr<vtkPolyData> xy_;
    Ptr<vtkActor> xyActor_;
    Ptr<vtkPolyData> xyOutline_; // core's workspaceSlice polygons at the same Z
    Ptr<vtkActor> xyOutlineActor_;
    double xyAreaMm2_ = 0;
    bool xyVisible_ = false;
    double xyZ_ = std::numeric_limits<double>::quiet_NaN();
    std::size_t xyCells_ = 0;
};

} // namespace delta::ui
