// WorkspaceScene: composes the 3D view's parts (robot actors, toolpath, workspace layers) on one
// renderer from a robot profile, a robot state and a program, and owns the camera.
#include "ui/view3d/workspace_scene.h"

#include "core/program/program.h"
#include "ui/view3d/robot_actors.h"
#include "ui/view3d/toolpath_actor.h"
#include "ui/view3d/workspace_layers.h"

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>

#include <algorithm>
#include <stdexcept>

namespace delta::ui {

struct WorkspaceScene::Impl {
    // The actors are added in this order (robot, toolpath, layers; the robot's frame and grid at
    // the first setProfile), as the scene always has.
    explicit Impl(vtkRenderer* r) : renderer(r), robot(r), toolpath(r), layers(r) {}
    vtkRenderer* renderer;
    RobotProfile profile;
    std::unique_ptr<Kinematics> kin;
    Drops drops = Drops::Zero();
    Eigen::Vector3d effector = Eigen::Vector3d::Zero();
    RobotActors robot;
    ToolpathActor toolpath;
    WorkspaceLayers layers;

    void placeRobot() {
        robot.place(profile, drops, effector);
        layers.followHeight(effector.z(), profile, *kin, robot.bedBounds());
    }
};

namespace {
vtkRenderer* checked(vtkRenderer* renderer) {
    if (!renderer)
        throw std::invalid_argument("WorkspaceScene: no renderer");
    renderer->SetBackground(sceneColors::background[0] / 255.0, sceneColors::background[1] / 255.0,
                            sceneColors::background[2] / 255.0);
    return renderer;
}
} // namespace

WorkspaceScene::WorkspaceScene(vtkRenderer* renderer, const RobotProfile& profile)
    : d(std::make_unique<Impl>(checked(renderer))) {
    setProfile(profile);
    setView(View::Iso);
}

WorkspaceScene::~WorkspaceScene() = default;

// ---- robot -------------------------------------------------------------------------------------

void WorkspaceScene::setProfile(const RobotProfile& profile) {
    d->profile = profile;
    d->kin = std::make_unique<Kinematics>(profile);
    d->robot.buildFixedParts(profile);
    Drops home;
    for (int c = 0; c < kColumnCount; ++c)
        home[c] = profile.columns[c].minDropMm;
    if (!setDrops(home)) {
        const double h = profile.columns[0].heightMm;
        if (!setEffectorPosition(Eigen::Vector3d(0, 0, 0.5 * h)))
            throw std::invalid_argument("WorkspaceScene: profile has no pose to show");
    }
    d->layers.forgetXy();
    d->layers.profileChanged(profile, *d->kin);
    d->layers.followHeight(d->effector.z(), profile, *d->kin, d->robot.bedBounds());
}

const RobotProfile& WorkspaceScene::profile() const {
    return d->profile;
}

bool WorkspaceScene::setDrops(const Drops& drops) {
    const std::optional<Eigen::Vector3d> p = d->kin->forward(drops);
    if (!p)
        return false;
    d->drops = drops;
    d->effector = *p;
    d->placeRobot();
    return true;
}

bool WorkspaceScene::setCounts(const EncoderCounts& counts) {
    return setDrops(d->kin->countsToDrops(counts));
}

bool WorkspaceScene::setEffectorPosition(const Eigen::Vector3d& positionMm) {
    const std::optional<Drops> drops = d->kin->inverse(positionMm);
    if (!drops)
        return false;
    d->drops = *drops;
    d->effector = positionMm;
    d->placeRobot();
    return true;
}

const Drops& WorkspaceScene::drops() const {
    return d->drops;
}
const Eigen::Vector3d& WorkspaceScene::effectorPosition() const {
    return d->effector;
}

// ---- toolpath ----------------------------------------------------------------------------------

void WorkspaceScene::setProgram(const Program& program) {
    d->toolpath.setProgram(program);
}
void WorkspaceScene::clearProgram() {
    setProgram(Program{});
}
void WorkspaceScene::setToolpathVisible(bool visible) {
    d->toolpath.setVisible(visible);
}
void WorkspaceScene::setProgress(std::size_t stepsDone) {
    d->toolpath.setProgress(stepsDone);
}
std::size_t WorkspaceScene::segmentCount() const {
    return d->toolpath.segmentCount();
}
SegmentKind WorkspaceScene::segmentKind(std::size_t segment) const {
    return d->toolpath.segmentKind(segment);
}
Rgb WorkspaceScene::segmentColor(std::size_t segment) const {
    return d->toolpath.segmentColor(segment);
}
std::optional<std::size_t> WorkspaceScene::currentSegment() const {
    return d->toolpath.currentSegment();
}

void WorkspaceScene::setLevelOfDetailEnabled(bool enabled) {
    d->toolpath.setLodEnabled(enabled);
}
bool WorkspaceScene::levelOfDetailEnabled() const {
    return d->toolpath.lodEnabled();
}
WorkspaceScene::PathDrawn WorkspaceScene::lastPathDrawn() const {
    return d->toolpath.lastDrawn();
}
std::size_t WorkspaceScene::buildLevelOfDetail() {
    return d->toolpath.buildLod();
}
bool WorkspaceScene::levelOfDetailUseful() const {
    return d->toolpath.lodUseful();
}
double WorkspaceScene::levelOfDetailToleranceMm() const {
    return d->toolpath.lodToleranceMm();
}
double WorkspaceScene::levelOfDetailBuildMs() const {
    return d->toolpath.lodBuildMs();
}
std::size_t WorkspaceScene::lodSegmentOf(std::size_t segment) const {
    return d->toolpath.lodSegmentOf(segment);
}
std::pair<Eigen::Vector3d, Eigen::Vector3d> WorkspaceScene::lodSegmentEnds(std::size_t lodSegment) const {
    return d->toolpath.lodSegmentEnds(lodSegment);
}
Rgb WorkspaceScene::lodDrawnColor(std::size_t segment) const {
    return d->toolpath.lodDrawnColor(segment);
}
std::pair<Eigen::Vector3d, Eigen::Vector3d> WorkspaceScene::segmentEnds(std::size_t segment) const {
    return d->toolpath.segmentEnds(segment);
}

// ---- layers ------------------------------------------------------------------------------------

void WorkspaceScene::setWorkspaceVisible(bool visible, double resolutionMm) {
    d->layers.setVolumeVisible(visible, resolutionMm, d->profile, *d->kin);
}
bool WorkspaceScene::workspaceVisible() const {
    return d->layers.volumeVisible();
}
std::size_t WorkspaceScene::workspaceTriangleCount() const {
    return d->layers.volumeTriangles();
}
double WorkspaceScene::workspaceVolumeMm3() const {
    return d->layers.volumeMm3();
}
void WorkspaceScene::setXyRegionVisible(bool visible) {
    d->layers.setXyVisible(visible, d->effector.z(), d->profile, *d->kin, d->robot.bedBounds());
}
bool WorkspaceScene::xyRegionVisible() const {
    return d->layers.xyVisible();
}
std::size_t WorkspaceScene::xyRegionCellCount() const {
    return d->layers.xyCells();
}
double WorkspaceScene::xyRegionZMm() const {
    return d->layers.xyZMm();
}
double WorkspaceScene::xyRegionAreaMm2() const {
    return d->layers.xyAreaMm2();
}

// ---- camera ------------------------------------------------------------------------------------

void WorkspaceScene::setView(View view) {
    vtkCamera* cam = d->renderer->GetActiveCamera();
    const double h =
        std::max({d->profile.columns[0].heightMm, d->profile.columns[1].heightMm, d->profile.columns[2].heightMm});
    const auto& bed = d->robot.bedBounds();
    const Eigen::Vector3d fp(0.5 * (bed[0] + bed[1]), 0.5 * (bed[2] + bed[3]), 0.45 * h);
    Eigen::Vector3d dir = -Eigen::Vector3d::UnitY();
    Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    switch (view) {
    case View::Iso:
        dir = Eigen::Vector3d(1.0, -1.3, 0.8).normalized();
        break;
    case View::Top:
        // Just short of the pole, so that the turntable orbit keeps +Y up on the screen.
        dir = Eigen::Vector3d(0, -0.002, 1).normalized();
        up = Eigen::Vector3d::UnitY();
        break;
    case View::Front:
        dir = -Eigen::Vector3d::UnitY();
        break;
    }
    const Eigen::Vector3d pos = fp + 1000.0 * dir;
    cam->SetFocalPoint(fp.data());
    cam->SetPosition(pos.data());
    cam->SetViewUp(up.data());
    resetCamera();
}

void WorkspaceScene::resetCamera() {
    double h = 0;
    for (const ColumnProfile& c : d->profile.columns)
        h = std::max(h, c.heightMm);
    const auto& bed = d->robot.bedBounds();
    double bounds[6] = {bed[0], bed[1], bed[2], bed[3], d->profile.minZMm - RobotActors::kBedThicknessMm, h};
    d->renderer->ResetCamera(bounds);
    // ResetCamera leaves a wide margin (it fits the bounding sphere); come 15 % closer.
    d->renderer->GetActiveCamera()->Dolly(1.15);
    d->renderer->ResetCameraClippingRange();
}

// ---- introspection -----------------------------------------------------------------------------

std::array<double, 16> WorkspaceScene::actorMatrix(Part part, int column, int index) const {
    vtkNew<vtkMatrix4x4> m;
    d->robot.actor(part, column, index)->GetMatrix(m);
    std::array<double, 16> out{};
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            out[std::size_t(r * 4 + c)] = m->GetElement(r, c);
    return out;
}

WorkspaceScene::LinkEnds WorkspaceScene::linkEnds(int column, int index) const {
    const std::array<double, 16> m = actorMatrix(Part::Link, column, index);
    auto apply = [&](double y) { return Eigen::Vector3d(m[1] * y + m[3], m[5] * y + m[7], m[9] * y + m[11]); };
    return {apply(-0.5), apply(0.5)}; // the cylinder runs from the runner joint (−0.5) to the effector (+0.5)
}

std::optional<Eigen::Vector2d> WorkspaceScene::projectToPixel(const Eigen::Vector3d& worldMm) const {
    vtkRenderer* r = d->renderer;
    r->SetWorldPoint(worldMm.x(), worldMm.y(), worldMm.z(), 1.0);
    r->WorldToDisplay();
    double disp[3];
    r->GetDisplayPoint(disp);
    if (!(disp[2] >= 0 && disp[2] <= 1))
        return std::nullopt;
    const int* size = r->GetRenderWindow() ? r->GetRenderWindow()->GetSize() : nullptr;
    if (!size)
        return std::nullopt;
    return Eigen::Vector2d(disp[0], double(size[1]) - 1.0 - disp[1]);
}

} // namespace delta::ui
