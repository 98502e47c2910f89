// WorkspaceLayers: the reachable volume and the XY region of the 3D scene.
#include "ui/view3d/workspace_layers.h"

#include "core/kinematics/workspace.h"

#include <vtkActor.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace delta::ui {

namespace {

constexpr double kXyCellMm = 5.0;

Rgb lerp(const Rgb& a, const Rgb& b, double t) {
    Rgb out{};
    for (int i = 0; i < 3; ++i)
        out[i] = std::uint8_t(std::lround(a[i] + (b[i] - a[i]) * t));
    return out;
}

} // namespace

Rgb WorkspaceScene::conditionColor(double conditionNumber) {
    constexpr Rgb good{60, 170, 80}, mid{235, 200, 50}, bad{210, 40, 40};
    if (!std::isfinite(conditionNumber))
        return bad;
    // Logarithmic from 1.5 (good) through 3 (mid) to 6 and above (bad).
    const double t = std::clamp(std::log(conditionNumber / 1.5) / std::log(4.0), 0.0, 1.0);
    return t < 0.5 ? lerp(good, mid, t * 2) : lerp(mid, bad, (t - 0.5) * 2);
}

WorkspaceLayers::WorkspaceLayers(vtkRenderer* renderer) : ScenePart(renderer) {
    volume_ = Ptr<vtkPolyData>::New();
    volumeActor_ = makeRgbActor(volume_, ScalarsOn::Points);
    volumeActor_->GetProperty()->SetOpacity(0.22);
    volumeActor_->GetProperty()->SetAmbient(0.5);
    volumeActor_->GetProperty()->SetDiffuse(0.5);
    volumeActor_->GetProperty()->BackfaceCullingOff();
    volumeActor_->SetVisibility(false);
    renderer->AddActor(volumeActor_);

    xy_ = Ptr<vtkPolyData>::New();
    xyActor_ = makeRgbActor(xy_, ScalarsOn::Cells);
    xyActor_->GetProperty()->SetOpacity(0.45);
    xyActor_->GetProperty()->LightingOff();
    xyActor_->SetVisibility(false);
    renderer->AddActor(xyActor_);
    xyOutline_ = Ptr<vtkPolyData>::New();
    xyOutlineActor_ = makeLineActor(xyOutline_, Rgb{20, 110, 50}, 2.5);
    xyOutlineActor_->SetVisibility(false);
    renderer->AddActor(xyOutlineActor_);
}

WorkspaceLayers::~WorkspaceLayers() {
    renderer_->RemoveActor(xyActor_);
    renderer_->RemoveActor(volumeActor_);
    renderer_->RemoveActor(xyOutlineActor_);
}

void WorkspaceLayers::setVolumeVisible(bool visible, double resolutionMm, const RobotProfile& profile,
                                       const Kinematics& kin) {
    if (visible && volumeResolution_ != resolutionMm)
        rebuildVolume(resolutionMm, profile, kin);
    volumeActor_->SetVisibility(visible);
}

bool WorkspaceLayers::volumeVisible() const {
    return volumeActor_->GetVisibility();
}

void WorkspaceLayers::profileChanged(const RobotProfile& profile, const Kinematics& kin) {
    if (volumeActor_->GetVisibility())
        rebuildVolume(volumeResolution_, profile, kin);
    else
        volumeResolution_ = 0;
}

void WorkspaceLayers::rebuildVolume(double resolutionMm, const RobotProfile& profile, const Kinematics& kin) {
    const Workspace ws = computeWorkspace(profile, resolutionMm, WorkspaceParts::VoxelsAndMesh);
    auto pts = Ptr<vtkPoints>::New();
    pts->SetNumberOfPoints(vtkIdType(ws.boundary.vertices.size()));
    auto colors = Ptr<vtkUnsignedCharArray>::New();
    colors->SetNumberOfComponents(3);
    colors->SetNumberOfTuples(vtkIdType(ws.boundary.vertices.size()));
    for (std::size_t i = 0; i < ws.boundary.vertices.size(); ++i) {
        const Eigen::Vector3d& v = ws.boundary.vertices[i];
        pts->SetPoint(vtkIdType(i), v.x(), v.y(), v.z());
        // Mesh vertices lie on voxel corners, half a voxel outside the reachable centres: tint
        // by the condition number there, or at the nearest point where it is defined.
        double cond = kin.conditionNumber(v);
        if (!std::isfinite(cond))
            cond = kin.conditionNumber(
                v + 0.5 * resolutionMm * (Eigen::Vector3d(0, 0, 0.5 * profile.columns[0].heightMm) - v).normalized());
        const Rgb c = WorkspaceScene::conditionColor(cond);
        colors->SetTypedTuple(vtkIdType(i), c.data());
    }
    auto polys = Ptr<vtkCellArray>::New();
    polys->AllocateExact(vtkIdType(ws.boundary.triangles.size()), vtkIdType(3 * ws.boundary.triangles.size()));
    for (const auto& t : ws.boundary.triangles) {
        const vtkIdType ids[3] = {vtkIdType(t[0]), vtkIdType(t[1]), vtkIdType(t[2])};
        polys->InsertNextCell(3, ids);
    }
    volume_->SetPoints(pts);
    volume_->SetPolys(polys);
    volume_->GetPointData()->SetScalars(colors);
    volume_->Modified();
    volumeResolution_ = resolutionMm;
    volumeMm3_ = ws.volumeMm3;
    volumeTriangles_ = ws.boundary.triangles.size();
}

void WorkspaceLayers::setXyVisible(bool visible, double zMm, const RobotProfile& profile, const Kinematics& kin,
                                   const std::array<double, 4>& bedBounds) {
    xyVisible_ = visible;
    if (visible && !(std::abs(zMm - xyZ_) < 1.0))
        rebuildXy(zMm, profile, kin, bedBounds);
    xyActor_->SetVisibility(visible);
    xyOutlineActor_->SetVisibility(visible);
}

void WorkspaceLayers::followHeight(double zMm, const RobotProfile& profile, const Kinematics& kin,
                                   const std::array<double, 4>& bedBounds) {
    if (xyVisible_ && !(std::abs(zMm - xyZ_) < 1.0))
        rebuildXy(zMm, profile, kin, bedBounds);
}

void WorkspaceLayers::rebuildXy(double zMm, const RobotProfile& profile, const Kinematics& kin,
                                const std::array<double, 4>& bedBounds) {
    xyZ_ = zMm;
    auto pts = Ptr<vtkPoints>::New();
    auto polys = Ptr<vtkCellArray>::New();
    auto colors = Ptr<vtkUnsignedCharArray>::New();
    colors->SetNumberOfComponents(3);
    const double z = xyZ_;
    xyCells_ = 0;
    for (double y = bedBounds[2]; y < bedBounds[3]; y += kXyCellMm) {
        for (double x = bedBounds[0]; x < bedBounds[1]; x += kXyCellMm) {
            const Eigen::Vector3d centre(x + 0.5 * kXyCellMm, y + 0.5 * kXyCellMm, z);
            if (!kin.check(centre).ok())
                continue;
            const vtkIdType base = pts->InsertNextPoint(x, y, z);
            pts->InsertNextPoint(x + kXyCellMm, y, z);
            pts->InsertNextPoint(x + kXyCellMm, y + kXyCellMm, z);
            pts->InsertNextPoint(x, y + kXyCellMm, z);
            const vtkIdType ids[4] = {base, base + 1, base + 2, base + 3};
            polys->InsertNextCell(4, ids);
            const Rgb c = WorkspaceScene::conditionColor(kin.conditionNumber(centre));
            colors->InsertNextTypedTuple(c.data());
            ++xyCells_;
        }
    }
    xy_->SetPoints(pts);
    xy_->SetPolys(polys);
    xy_->GetCellData()->SetScalars(colors);
    xy_->Modified();
    rebuildXyOutline(z, profile);
}

void WorkspaceLayers::rebuildXyOutline(double zMm, const RobotProfile& profile) {
    const XYRegion region = workspaceSlice(profile, zMm, 2.0);
    xyAreaMm2_ = region.areaMm2;
    auto opts = Ptr<vtkPoints>::New();
    auto olines = Ptr<vtkCellArray>::New();
    for (const Polygon& poly : region.polygons) {
        if (poly.vertices.size() < 2)
            continue;
        std::vector<vtkIdType> ids;
        for (const Eigen::Vector2d& v : poly.vertices)
            ids.push_back(opts->InsertNextPoint(v.x(), v.y(), zMm + 0.5));
        ids.push_back(ids.front());
        olines->InsertNextCell(vtkIdType(ids.size()), ids.data());
    }
    xyOutline_->SetPoints(opts);
    xyOutline_->SetLines(olines);
    xyOutline_->Modified();
}

} // namespace delta::ui
