// RobotActors: the robot's actors in the 3D scene (bed and its grid, columns and top frame,
// runners, link pairs, effector), built from a profile and placed from a pose.
#pragma once

#include "core/kinematics/kinematics.h"
#include "core/profile/robot_profile.h"
#include "ui/view3d/scene_actors.h"

#include <Eigen/Core>

#include <array>

class vtkActor;
class vtkRenderer;

namespace delta::ui {

class RobotActors : ScenePart {
public:
    // Adds the actors to `renderer` (which must outlive them); the destructor removes them.
    explicit RobotActors(vtkRenderer* renderer);
    ~RobotActors();

    // The fixed parts: bed (and the bounds it covers), columns, top frame, bed grid.
    void buildFixedParts(const RobotProfile& profile);
    // Runners at their drops, the effector at its position, the links between them.
    void place(const RobotProfile& profile, const Drops& drops, const Eigen::Vector3d& effectorMm);

    vtkActor* actor(WorkspaceScene::Part part, int column, int index) const;
    // xmin xmax ymin ymax of the bed [mm].
    const std::array<double, 4>& bedBounds() const { return bedBounds_; }
    static constexpr double kBedThicknessMm = 6.0;

private:
    void buildFrame(const RobotProfile& profile);
    void buildGrid(const RobotProfile& profile);

    Ptr<vtkActor> bed_, grid_, frame_, effector_;
    std::array<Ptr<vtkActor>, kColumnCount> columns_, runners_;
    std::array<std::array<Ptr<vtkActor>, 2>, kColumnCount> links_;
    std::array<double, 4> bedBounds_{0, 0, 0, 0};
};

} // namespace delta::ui
