// RobotActors: the robot's actors in the 3D scene, built from a profile and placed from a pose.
#include "ui/view3d/robot_actors.h"

#include <vtkActor.h>
#include <vtkCellArray.h>
#include <vtkCubeSource.h>
#include <vtkCylinderSource.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace delta::ui {

namespace {

constexpr double kColumnSideMm = 20.0;
constexpr double kRunnerSideMm = 34.0;
constexpr double kRunnerHeightMm = 30.0;
constexpr double kLinkRadiusMm = 3.0;
constexpr double kEffectorThicknessMm = 8.0;
constexpr double kBedMarginMm = 70.0;

// A matrix that maps the unit cylinder (axis along Y from −0.5 to 0.5, radius 1) onto the
// cylinder from a to b with the given radius.
void cylinderMatrix(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, vtkMatrix4x4* m) {
    const Eigen::Vector3d axis = b - a;
    const double length = axis.norm();
    const Eigen::Vector3d dir = length > 0 ? Eigen::Vector3d(axis / length) : Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d helper = std::abs(dir.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d u = dir.cross(helper).normalized();
    const Eigen::Vector3d w = u.cross(dir);
    const Eigen::Vector3d mid = 0.5 * (a + b);
    for (int r = 0; r < 3; ++r) {
        m->SetElement(r, 0, u[r] * radius);
        m->SetElement(r, 1, dir[r] * length);
        m->SetElement(r, 2, w[r] * radius);
        m->SetElement(r, 3, mid[r]);
    }
    m->SetElement(3, 0, 0);
    m->SetElement(3, 1, 0);
    m->SetElement(3, 2, 0);
    m->SetElement(3, 3, 1);
}

} // namespace

RobotActors::RobotActors(vtkRenderer* renderer) : ScenePart(renderer) {
    auto cube = Ptr<vtkCubeSource>::New(); // unit cube centred on the origin
    auto cylinder = Ptr<vtkCylinderSource>::New();
    cylinder->SetRadius(1.0);
    cylinder->SetHeight(1.0);
    cylinder->SetResolution(16);
    auto disc = Ptr<vtkCylinderSource>::New();
    disc->SetRadius(WorkspaceScene::kEffectorRadiusMm);
    disc->SetHeight(kEffectorThicknessMm);
    disc->SetResolution(40);

    bed_ = makeActor(cube);
    setColor(bed_, sceneColors::bed, 0.5, 0.5);
    renderer->AddActor(bed_);
    for (int c = 0; c < kColumnCount; ++c) {
        columns_[c] = makeActor(cube);
        setColor(columns_[c], sceneColors::column);
        renderer->AddActor(columns_[c]);
        runners_[c] = makeActor(cube);
        runners_[c]->SetScale(kRunnerSideMm, kRunnerSideMm, kRunnerHeightMm);
        setColor(runners_[c], sceneColors::runner);
        renderer->AddActor(runners_[c]);
        for (int k = 0; k < 2; ++k) {
            links_[c][k] = makeActor(cylinder);
            setColor(links_[c][k], sceneColors::link);
            renderer->AddActor(links_[c][k]);
        }
    }
    effector_ = makeActor(disc);
    effector_->SetOrientation(90, 0, 0); // the cylinder's axis (Y) to vertical
    setColor(effector_, sceneColors::effector, 0.45, 0.55);
    renderer->AddActor(effector_);
}

RobotActors::~RobotActors() {
    for (vtkActor* a : {bed_.Get(), grid_.Get(), frame_.Get(), effector_.Get()})
        if (a)
            renderer_->RemoveActor(a);
    for (int c = 0; c < kColumnCount; ++c) {
        renderer_->RemoveActor(columns_[c]);
        renderer_->RemoveActor(runners_[c]);
        renderer_->RemoveActor(links_[c][0]);
        renderer_->RemoveActor(links_[c][1]);
    }
}

void RobotActors::buildFixedParts(const RobotProfile& profile) {
    double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
    for (const ColumnProfile& c : profile.columns) {
        xmin = std::min(xmin, c.axisXMm);
        xmax = std::max(xmax, c.axisXMm);
        ymin = std::min(ymin, c.axisYMm);
        ymax = std::max(ymax, c.axisYMm);
    }
    bedBounds_ = {xmin - kBedMarginMm, xmax + kBedMarginMm, ymin - kBedMarginMm, ymax + kBedMarginMm};
    const auto [bx0, bx1, by0, by1] = bedBounds_;
    bed_->SetPosition(0.5 * (bx0 + bx1), 0.5 * (by0 + by1), profile.minZMm - 0.5 * kBedThicknessMm);
    bed_->SetScale(bx1 - bx0, by1 - by0, kBedThicknessMm);
    for (int c = 0; c < kColumnCount; ++c) {
        const ColumnProfile& col = profile.columns[c];
        columns_[c]->SetPosition(col.axisXMm, col.axisYMm, 0.5 * col.heightMm);
        columns_[c]->SetScale(kColumnSideMm, kColumnSideMm, col.heightMm);
    }
    buildFrame(profile);
    buildGrid(profile);
}

// The top frame joining the column tops.
void RobotActors::buildFrame(const RobotProfile& profile) {
    if (frame_)
        renderer_->RemoveActor(frame_);
    auto data = Ptr<vtkPolyData>::New();
    auto pts = Ptr<vtkPoints>::New();
    auto lines = Ptr<vtkCellArray>::New();
    for (int c = 0; c < kColumnCount; ++c)
        pts->InsertNextPoint(profile.columns[c].axisXMm, profile.columns[c].axisYMm, profile.columns[c].heightMm);
    for (int c = 0; c < kColumnCount; ++c) {
        const vtkIdType ids[2] = {c, (c + 1) % kColumnCount};
        lines->InsertNextCell(2, ids);
    }
    data->SetPoints(pts);
    data->SetLines(lines);
    frame_ = makeLineActor(data, sceneColors::column, 4.0);
    renderer_->AddActor(frame_);
}

// A 50 mm grid on the bed.
void RobotActors::buildGrid(const RobotProfile& profile) {
    if (grid_)
        renderer_->RemoveActor(grid_);
    const auto [xmin, xmax, ymin, ymax] = bedBounds_;
    auto data = Ptr<vtkPolyData>::New();
    auto pts = Ptr<vtkPoints>::New();
    auto lines = Ptr<vtkCellArray>::New();
    const double step = 50.0, z = profile.minZMm + 0.2;
    for (double x = std::ceil(xmin / step) * step; x <= xmax; x += step) {
        const vtkIdType a = pts->InsertNextPoint(x, ymin, z), b = pts->InsertNextPoint(x, ymax, z);
        const vtkIdType ids[2] = {a, b};
        lines->InsertNextCell(2, ids);
    }
    for (double y = std::ceil(ymin / step) * step; y <= ymax; y += step) {
        const vtkIdType a = pts->InsertNextPoint(xmin, y, z), b = pts->InsertNextPoint(xmax, y, z);
        const vtkIdType ids[2] = {a, b};
        lines->InsertNextCell(2, ids);
    }
    data->SetPoints(pts);
    data->SetLines(lines);
    grid_ = makeLineActor(data, Rgb{190, 182, 165}, 1.0);
    renderer_->AddActor(grid_);
}

void RobotActors::place(const RobotProfile& profile, const Drops& drops, const Eigen::Vector3d& effectorMm) {
    effector_->SetPosition(effectorMm.x(), effectorMm.y(), effectorMm.z());
    for (int c = 0; c < kColumnCount; ++c) {
        const ColumnProfile& col = profile.columns[c];
        const Eigen::Vector3d joint(col.axisXMm, col.axisYMm, col.heightMm - drops[c]);
        runners_[c]->SetPosition(joint.x(), joint.y(), joint.z());
        const Eigen::Vector3d effJoint = effectorMm + Eigen::Vector3d(col.effectorOffsetXMm, col.effectorOffsetYMm, 0);
        // The pair lies along the horizontal perpendicular to the column's direction from the bed
        // centre; both links are translated copies of the kinematic link (a parallelogram).
        Eigen::Vector3d tangent(-col.axisYMm, col.axisXMm, 0);
        tangent = tangent.norm() > 0 ? Eigen::Vector3d(tangent.normalized()) : Eigen::Vector3d::UnitX();
        for (int k = 0; k < 2; ++k) {
            const Eigen::Vector3d shift = (k == 0 ? -0.5 : 0.5) * WorkspaceScene::kLinkPairSpacingMm * tangent;
            auto lm = Ptr<vtkMatrix4x4>::New();
            cylinderMatrix(joint + shift, effJoint + shift, kLinkRadiusMm, lm);
            links_[c][k]->SetUserMatrix(lm);
        }
    }
}

vtkActor* RobotActors::actor(WorkspaceScene::Part part, int column, int index) const {
    switch (part) {
    case WorkspaceScene::Part::Effector:
        return effector_;
    case WorkspaceScene::Part::Runner:
        return runners_.at(std::size_t(column));
    case WorkspaceScene::Part::Column:
        return columns_.at(std::size_t(column));
    case WorkspaceScene::Part::Link:
        return links_.at(std::size_t(column)).at(std::size_t(index));
    }
    return nullptr;
}

} // namespace delta::ui
