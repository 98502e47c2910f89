// WorkspaceScene: builds and updates the VTK actors of the 3D view from a robot profile, a robot state and a program.
#include "ui/view3d/workspace_scene.h"

#include "core/kinematics/workspace.h"
#include "core/program/program.h"

#include <vtkActor.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkCubeSource.h>
#include <vtkCylinderSource.h>
#include <vtkFloatArray.h>
#include <vtkIdTypeArray.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkShaderProperty.h>
#include <vtkSmartPointer.h>
#include <vtkUniforms.h>
#include <vtkUnsignedCharArray.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace delta::ui {

namespace {

template <typename T> using Ptr = vtkSmartPointer<T>;

void setColor(vtkActor* actor, const Rgb& c, double ambient = 0.3, double diffuse = 0.7) {
    actor->GetProperty()->SetColor(c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
    actor->GetProperty()->SetAmbient(ambient);
    actor->GetProperty()->SetDiffuse(diffuse);
    actor->GetProperty()->SetSpecular(0.0);
}

Ptr<vtkActor> makeActor(vtkAlgorithm* source) {
    auto mapper = Ptr<vtkPolyDataMapper>::New();
    mapper->SetInputConnection(source->GetOutputPort());
    auto actor = Ptr<vtkActor>::New();
    actor->SetMapper(mapper);
    return actor;
}

Ptr<vtkActor> makeActor(vtkPolyData* data) {
    auto mapper = Ptr<vtkPolyDataMapper>::New();
    mapper->SetInputData(data);
    auto actor = Ptr<vtkActor>::New();
    actor->SetMapper(mapper);
    return actor;
}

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

Rgb lerp(const Rgb& a, const Rgb& b, double t) {
    Rgb out{};
    for (int i = 0; i < 3; ++i)
        out[i] = std::uint8_t(std::lround(a[i] + (b[i] - a[i]) * t));
    return out;
}

constexpr double kColumnSideMm = 20.0;
constexpr double kRunnerSideMm = 34.0;
constexpr double kRunnerHeightMm = 30.0;
constexpr double kLinkRadiusMm = 3.0;
constexpr double kEffectorThicknessMm = 8.0;
constexpr double kBedThicknessMm = 6.0;
constexpr double kBedMarginMm = 70.0;
constexpr double kXyCellMm = 5.0;

// Level of detail. A frame is interactive when the render window's desired update rate is above
// this (VTK's interactor uses 15 frames/s moving and 0.0001 still; VtkWidget 30 and 0.0001).
constexpr double kInteractiveRateAbove = 1.0;
// Decimation tolerance as a fraction of the path's bounding-box diagonal, and its floor [mm].
constexpr double kLodRelativeTolerance = 1e-3;
constexpr double kLodMinToleranceMm = 1e-3;
// At most this many original segments per decimated one (bounds the done overlay and the
// Douglas-Peucker work per run).
constexpr std::size_t kLodMaxRun = 256;
// Above this many decimated segments the tolerance is raised (×4, up to three times).
constexpr std::size_t kLodBudget = 100000;

// The fragment-shader replacement that colours done segments: the cell colours are the pending
// colours of each segment's kind; primitives before the `doneSegments` uniform (the line
// primitive's index is the cell's) take the done colour of the nearer kind. Inserted just
// before the lighting, where the colour of the fragment (ambientColor + diffuseColor) is final.
void addDoneShader(vtkActor* actor) {
    auto glsl = [](const Rgb& c) {
        return "vec3(" + std::to_string(c[0] / 255.0) + ", " + std::to_string(c[1] / 255.0) + ", " +
               std::to_string(c[2] / 255.0) + ")";
    };
    const std::string code = "  if (gl_PrimitiveID < doneSegments) {\n"
                             "    vec3 c = ambientColor + diffuseColor;\n"
                             "    bool draw = distance(c, " +
                             glsl(sceneColors::drawPending) + ") < distance(c, " + glsl(sceneColors::travelPending) +
                             ");\n"
                             "    ambientColor = draw ? " +
                             glsl(sceneColors::drawDone) + " : " + glsl(sceneColors::travelDone) +
                             ";\n"
                             "    diffuseColor = vec3(0.0);\n"
                             "  }\n"
                             "  //VTK::Light::Impl\n";
    actor->GetShaderProperty()->AddFragmentShaderReplacement("//VTK::Light::Impl", true, code, false);
}

void setDoneUniform(vtkActor* actor, std::size_t done) {
    actor->GetShaderProperty()->GetFragmentCustomUniforms()->SetUniformi("doneSegments", int(done));
}

// A toolpath actor: one line cell per segment, per-cell colours used directly, unlit, 1 px
// (a wider line makes VTK expand every segment to a quad in a geometry shader, which llvmpipe
// runs on one thread: a 1 M-segment path then orbits at a few frames/s).
Ptr<vtkActor> makePathActor(vtkPolyData* data) {
    Ptr<vtkActor> actor = makeActor(data);
    auto* mapper = vtkPolyDataMapper::SafeDownCast(actor->GetMapper());
    mapper->SetScalarModeToUseCellData();
    mapper->SetColorModeToDirectScalars();
    mapper->ScalarVisibilityOn();
    actor->GetProperty()->SetAmbient(1.0);
    actor->GetProperty()->SetDiffuse(0.0);
    actor->GetProperty()->SetLineWidth(1.0);
    actor->GetProperty()->LightingOff();
    addDoneShader(actor);
    setDoneUniform(actor, 0);
    actor->SetVisibility(false);
    return actor;
}

Rgb doneColorOf(const Rgb& pending) {
    return pending == sceneColors::drawPending ? sceneColors::drawDone : sceneColors::travelDone;
}

} // namespace

struct WorkspaceScene::Impl {
    vtkRenderer* renderer = nullptr;
    RobotProfile profile;
    std::unique_ptr<Kinematics> kin;
    Drops drops = Drops::Zero();
    Eigen::Vector3d effector = Eigen::Vector3d::Zero();

    Ptr<vtkActor> bed, grid, frame, effectorActor;
    std::array<Ptr<vtkActor>, kColumnCount> columns, runners;
    std::array<std::array<Ptr<vtkActor>, 2>, kColumnCount> links;
    double bedBounds[4] = {0, 0, 0, 0}; // xmin xmax ymin ymax

    // Toolpath.
    Ptr<vtkPolyData> path;
    Ptr<vtkFloatArray> pathCoords; // the path's points and connectivity, as set
    Ptr<vtkIdTypeArray> pathConnectivity;
    Ptr<vtkUnsignedCharArray> pathColors;
    Ptr<vtkActor> pathActor;
    Ptr<vtkPolyData> current;
    Ptr<vtkActor> currentActor;
    std::vector<std::uint32_t> segmentStep; // step index of each segment
    std::vector<SegmentKind> segmentKinds;
    std::size_t stepCount = 0;
    std::size_t progress = 0;
    std::size_t doneSegments = 0;
    bool pathVisible = true;

    // Level of detail: the decimated path, built lazily per program.
    bool lodEnabled = true;
    bool lodBuilt = false;
    bool lodUseful = false;
    double lodToleranceMm = 0;
    double lodBuildMs = 0;
    Ptr<vtkPolyData> lod;
    Ptr<vtkUnsignedCharArray> lodColors;
    Ptr<vtkActor> lodActor;
    // Decimated segments (runs) before dropping retraces: the first original segment of each,
    // and the cell of the decimated polydata that draws each (its own, or a later retrace's).
    std::vector<std::uint32_t> lodFirst;
    std::vector<std::uint32_t> lodCellOf;
    std::vector<std::uint32_t> lodKept; // the runs that have a cell, ascending (cell c is run lodKept[c])
    std::size_t lodDone = 0;            // cells wholly done (the LOD's uniform)
    // The done part of the decimated segment in progress (its first `partialSegments` original
    // segments), drawn over it in the done colour.
    Ptr<vtkPolyData> partial;
    Ptr<vtkActor> partialActor;
    std::size_t partialSegments = 0;
    double lodOverlayT = 0; // the overlay covers the cell from its start to this fraction
    PathDrawn lastDrawn = PathDrawn::None;
    vtkNew<vtkCallbackCommand> startObserver;
    unsigned long startObserverTag = 0;
    void buildLod();
    void updateLodProgress();
    void beforeRender();

    // Workspace boundary layer.
    Ptr<vtkPolyData> volume;
    Ptr<vtkActor> volumeActor;
    double volumeResolution = 0;
    double volumeMm3 = 0;
    std::size_t volumeTriangles = 0;
    void rebuildVolume(double resolutionMm);

    // XY region layer.
    Ptr<vtkPolyData> xy;
    Ptr<vtkActor> xyActor;
    Ptr<vtkPolyData> xyOutline; // core's workspaceSlice polygons at the same Z
    Ptr<vtkActor> xyOutlineActor;
    double xyAreaMm2 = 0;
    bool xyVisible = false;
    double xyZ = std::numeric_limits<double>::quiet_NaN();
    std::size_t xyCells = 0;

    void buildFixedParts();
    void placeRobot();
    void rebuildXy();
    Rgb colorOf(std::size_t segment) const {
        const bool done = segment < doneSegments;
        if (segmentKinds[segment] == SegmentKind::Draw)
            return done ? sceneColors::drawDone : sceneColors::drawPending;
        return done ? sceneColors::travelDone : sceneColors::travelPending;
    }
    // Done/pending colouring costs one uniform: the data (points, cells, the per-cell kind
    // colours) is uploaded once per program, never on progress.
    void setDoneUniform() {
        ui::setDoneUniform(pathActor, doneSegments);
        updateLodProgress();
    }
    void updateCurrent();
};

WorkspaceScene::WorkspaceScene(vtkRenderer* renderer, const RobotProfile& profile) : d(std::make_unique<Impl>()) {
    if (!renderer)
        throw std::invalid_argument("WorkspaceScene: no renderer");
    d->renderer = renderer;
    renderer->SetBackground(sceneColors::background[0] / 255.0, sceneColors::background[1] / 255.0,
                            sceneColors::background[2] / 255.0);

    auto cube = Ptr<vtkCubeSource>::New(); // unit cube centred on the origin
    auto cylinder = Ptr<vtkCylinderSource>::New();
    cylinder->SetRadius(1.0);
    cylinder->SetHeight(1.0);
    cylinder->SetResolution(16);
    auto disc = Ptr<vtkCylinderSource>::New();
    disc->SetRadius(kEffectorRadiusMm);
    disc->SetHeight(kEffectorThicknessMm);
    disc->SetResolution(40);

    d->bed = makeActor(cube);
    setColor(d->bed, sceneColors::bed, 0.5, 0.5);
    renderer->AddActor(d->bed);
    for (int c = 0; c < kColumnCount; ++c) {
        d->columns[c] = makeActor(cube);
        setColor(d->columns[c], sceneColors::column);
        renderer->AddActor(d->columns[c]);
        d->runners[c] = makeActor(cube);
        d->runners[c]->SetScale(kRunnerSideMm, kRunnerSideMm, kRunnerHeightMm);
        setColor(d->runners[c], sceneColors::runner);
        renderer->AddActor(d->runners[c]);
        for (int k = 0; k < 2; ++k) {
            d->links[c][k] = makeActor(cylinder);
            setColor(d->links[c][k], sceneColors::link);
            renderer->AddActor(d->links[c][k]);
        }
    }
    d->effectorActor = makeActor(disc);
    d->effectorActor->SetOrientation(90, 0, 0); // the cylinder's axis (Y) to vertical
    setColor(d->effectorActor, sceneColors::effector, 0.45, 0.55);
    renderer->AddActor(d->effectorActor);

    // Toolpath: empty until a program is set.
    d->path = Ptr<vtkPolyData>::New();
    d->pathColors = Ptr<vtkUnsignedCharArray>::New();
    d->pathColors->SetNumberOfComponents(3);
    d->pathColors->SetName("state");
    d->path->SetPoints(Ptr<vtkPoints>::New());
    d->path->SetLines(Ptr<vtkCellArray>::New());
    d->path->GetCellData()->SetScalars(d->pathColors);
    d->pathActor = makePathActor(d->path);
    d->setDoneUniform();
    renderer->AddActor(d->pathActor);

    d->lod = Ptr<vtkPolyData>::New();
    d->lodColors = Ptr<vtkUnsignedCharArray>::New();
    d->lodColors->SetNumberOfComponents(3);
    d->lodColors->SetName("state");
    d->lod->SetPoints(Ptr<vtkPoints>::New());
    d->lod->SetLines(Ptr<vtkCellArray>::New());
    d->lod->GetCellData()->SetScalars(d->lodColors);
    d->lodActor = makePathActor(d->lod);
    renderer->AddActor(d->lodActor);
    d->partial = Ptr<vtkPolyData>::New();
    d->partial->SetPoints(Ptr<vtkPoints>::New());
    d->partial->SetLines(Ptr<vtkCellArray>::New());
    d->partialActor = makeActor(d->partial);
    d->partialActor->GetProperty()->SetLineWidth(1.0);
    d->partialActor->GetProperty()->LightingOff();
    // It lies along the decimated segment (the same line): pulled towards the camera by a small
    // depth bias, or the pending segment under it wins the depth test on most of its pixels.
    d->partialActor->GetShaderProperty()->AddVertexShaderReplacement(
        "//VTK::PositionVC::Impl", true, "//VTK::PositionVC::Impl\n  gl_Position.z -= 1e-4 * gl_Position.w;\n", false);
    d->partialActor->SetVisibility(false);
    renderer->AddActor(d->partialActor);

    // Chooses the full or the decimated path at the start of every frame.
    d->startObserver->SetClientData(d.get());
    d->startObserver->SetCallback(
        [](vtkObject*, unsigned long, void* impl, void*) { static_cast<Impl*>(impl)->beforeRender(); });
    d->startObserverTag = renderer->AddObserver(vtkCommand::StartEvent, d->startObserver);

    d->current = Ptr<vtkPolyData>::New();
    {
        auto pts = Ptr<vtkPoints>::New();
        pts->SetNumberOfPoints(2);
        pts->SetPoint(0, 0, 0, 0);
        pts->SetPoint(1, 0, 0, 0);
        d->current->SetPoints(pts);
        auto lines = Ptr<vtkCellArray>::New();
        const vtkIdType ids[2] = {0, 1};
        lines->InsertNextCell(2, ids);
        d->current->SetLines(lines);
    }
    d->currentActor = makeActor(d->current);
    setColor(d->currentActor, sceneColors::currentSegment, 1.0, 0.0);
    d->currentActor->GetProperty()->SetLineWidth(5.0);
    d->currentActor->GetProperty()->LightingOff();
    d->currentActor->SetVisibility(false);
    renderer->AddActor(d->currentActor);

    d->volume = Ptr<vtkPolyData>::New();
    d->volumeActor = makeActor(d->volume);
    {
        auto* mapper = vtkPolyDataMapper::SafeDownCast(d->volumeActor->GetMapper());
        mapper->SetScalarModeToUsePointData();
        mapper->SetColorModeToDirectScalars();
    }
    d->volumeActor->GetProperty()->SetOpacity(0.22);
    d->volumeActor->GetProperty()->SetAmbient(0.5);
    d->volumeActor->GetProperty()->SetDiffuse(0.5);
    d->volumeActor->GetProperty()->BackfaceCullingOff();
    d->volumeActor->SetVisibility(false);
    renderer->AddActor(d->volumeActor);

    d->xy = Ptr<vtkPolyData>::New();
    d->xyActor = makeActor(d->xy);
    {
        auto* mapper = vtkPolyDataMapper::SafeDownCast(d->xyActor->GetMapper());
        mapper->SetScalarModeToUseCellData();
        mapper->SetColorModeToDirectScalars();
    }
    d->xyActor->GetProperty()->SetOpacity(0.45);
    d->xyActor->GetProperty()->LightingOff();
    d->xyActor->SetVisibility(false);
    renderer->AddActor(d->xyActor);
    d->xyOutline = Ptr<vtkPolyData>::New();
    d->xyOutlineActor = makeActor(d->xyOutline);
    setColor(d->xyOutlineActor, Rgb{20, 110, 50}, 1.0, 0.0);
    d->xyOutlineActor->GetProperty()->SetLineWidth(2.5);
    d->xyOutlineActor->GetProperty()->LightingOff();
    d->xyOutlineActor->SetVisibility(false);
    renderer->AddActor(d->xyOutlineActor);

    setProfile(profile);
    setView(View::Iso);
}

WorkspaceScene::~WorkspaceScene() {
    vtkRenderer* r = d->renderer;
    r->RemoveObserver(d->startObserverTag);
    for (vtkActor* a : {d->bed.Get(), d->grid.Get(), d->frame.Get(), d->effectorActor.Get(), d->pathActor.Get(),
                        d->lodActor.Get(), d->partialActor.Get(), d->currentActor.Get(), d->xyActor.Get(),
                        d->volumeActor.Get(), d->xyOutlineActor.Get()})
        if (a)
            r->RemoveActor(a);
    for (int c = 0; c < kColumnCount; ++c) {
        r->RemoveActor(d->columns[c]);
        r->RemoveActor(d->runners[c]);
        r->RemoveActor(d->links[c][0]);
        r->RemoveActor(d->links[c][1]);
    }
}

void WorkspaceScene::Impl::buildFixedParts() {
    double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
    for (const ColumnProfile& c : profile.columns) {
        xmin = std::min(xmin, c.axisXMm);
        xmax = std::max(xmax, c.axisXMm);
        ymin = std::min(ymin, c.axisYMm);
        ymax = std::max(ymax, c.axisYMm);
    }
    xmin -= kBedMarginMm;
    xmax += kBedMarginMm;
    ymin -= kBedMarginMm;
    ymax += kBedMarginMm;
    bedBounds[0] = xmin;
    bedBounds[1] = xmax;
    bedBounds[2] = ymin;
    bedBounds[3] = ymax;
    bed->SetPosition(0.5 * (xmin + xmax), 0.5 * (ymin + ymax), profile.minZMm - 0.5 * kBedThicknessMm);
    bed->SetScale(xmax - xmin, ymax - ymin, kBedThicknessMm);

    for (int c = 0; c < kColumnCount; ++c) {
        const ColumnProfile& col = profile.columns[c];
        columns[c]->SetPosition(col.axisXMm, col.axisYMm, 0.5 * col.heightMm);
        columns[c]->SetScale(kColumnSideMm, kColumnSideMm, col.heightMm);
    }

    // The top frame joining the column tops, and a 50 mm grid on the bed.
    if (frame)
        renderer->RemoveActor(frame);
    if (grid)
        renderer->RemoveActor(grid);
    {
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
        frame = makeActor(data);
        setColor(frame, sceneColors::column, 1.0, 0.0);
        frame->GetProperty()->SetLineWidth(4.0);
        frame->GetProperty()->LightingOff();
        renderer->AddActor(frame);
    }
    {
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
        grid = makeActor(data);
        setColor(grid, Rgb{190, 182, 165}, 1.0, 0.0);
        grid->GetProperty()->LightingOff();
        renderer->AddActor(grid);
    }
}

void WorkspaceScene::Impl::placeRobot() {
    effectorActor->SetPosition(effector.x(), effector.y(), effector.z());
    vtkNew<vtkMatrix4x4> m;
    for (int c = 0; c < kColumnCount; ++c) {
        const ColumnProfile& col = profile.columns[c];
        const Eigen::Vector3d joint(col.axisXMm, col.axisYMm, col.heightMm - drops[c]);
        runners[c]->SetPosition(joint.x(), joint.y(), joint.z());
        const Eigen::Vector3d effJoint = effector + Eigen::Vector3d(col.effectorOffsetXMm, col.effectorOffsetYMm, 0);
        // The pair lies along the horizontal perpendicular to the column's direction from the bed
        // centre; both links are translated copies of the kinematic link (a parallelogram).
        Eigen::Vector3d tangent(-col.axisYMm, col.axisXMm, 0);
        tangent = tangent.norm() > 0 ? Eigen::Vector3d(tangent.normalized()) : Eigen::Vector3d::UnitX();
        for (int k = 0; k < 2; ++k) {
            const Eigen::Vector3d shift = (k == 0 ? -0.5 : 0.5) * kLinkPairSpacingMm * tangent;
            auto lm = Ptr<vtkMatrix4x4>::New();
            cylinderMatrix(joint + shift, effJoint + shift, kLinkRadiusMm, lm);
            links[c][k]->SetUserMatrix(lm);
        }
    }
    if (xyVisible && !(std::abs(effector.z() - xyZ) < 1.0))
        rebuildXy();
}

Rgb WorkspaceScene::conditionColor(double conditionNumber) {
    constexpr Rgb good{60, 170, 80}, mid{235, 200, 50}, bad{210, 40, 40};
    if (!std::isfinite(conditionNumber))
        return bad;
    // Logarithmic from 1.5 (good) through 3 (mid) to 6 and above (bad).
    const double t = std::clamp(std::log(conditionNumber / 1.5) / std::log(4.0), 0.0, 1.0);
    return t < 0.5 ? lerp(good, mid, t * 2) : lerp(mid, bad, (t - 0.5) * 2);
}

void WorkspaceScene::Impl::rebuildXy() {
    xyZ = effector.z();
    auto pts = Ptr<vtkPoints>::New();
    auto polys = Ptr<vtkCellArray>::New();
    auto colors = Ptr<vtkUnsignedCharArray>::New();
    colors->SetNumberOfComponents(3);
    const double z = xyZ;
    xyCells = 0;
    for (double y = bedBounds[2]; y < bedBounds[3]; y += kXyCellMm) {
        for (double x = bedBounds[0]; x < bedBounds[1]; x += kXyCellMm) {
            const Eigen::Vector3d centre(x + 0.5 * kXyCellMm, y + 0.5 * kXyCellMm, z);
            if (!kin->check(centre).ok())
                continue;
            const vtkIdType base = pts->InsertNextPoint(x, y, z);
            pts->InsertNextPoint(x + kXyCellMm, y, z);
            pts->InsertNextPoint(x + kXyCellMm, y + kXyCellMm, z);
            pts->InsertNextPoint(x, y + kXyCellMm, z);
            const vtkIdType ids[4] = {base, base + 1, base + 2, base + 3};
            polys->InsertNextCell(4, ids);
            const Rgb c = conditionColor(kin->conditionNumber(centre));
            colors->InsertNextTypedTuple(c.data());
            ++xyCells;
        }
    }
    xy->SetPoints(pts);
    xy->SetPolys(polys);
    xy->GetCellData()->SetScalars(colors);
    xy->Modified();

    const XYRegion region = workspaceSlice(profile, z, 2.0);
    xyAreaMm2 = region.areaMm2;
    auto opts = Ptr<vtkPoints>::New();
    auto olines = Ptr<vtkCellArray>::New();
    for (const Polygon& poly : region.polygons) {
        if (poly.vertices.size() < 2)
            continue;
        std::vector<vtkIdType> ids;
        for (const Eigen::Vector2d& v : poly.vertices)
            ids.push_back(opts->InsertNextPoint(v.x(), v.y(), z + 0.5));
        ids.push_back(ids.front());
        olines->InsertNextCell(vtkIdType(ids.size()), ids.data());
    }
    xyOutline->SetPoints(opts);
    xyOutline->SetLines(olines);
    xyOutline->Modified();
}

void WorkspaceScene::Impl::rebuildVolume(double resolutionMm) {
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
        double cond = kin->conditionNumber(v);
        if (!std::isfinite(cond))
            cond = kin->conditionNumber(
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
    volume->SetPoints(pts);
    volume->SetPolys(polys);
    volume->GetPointData()->SetScalars(colors);
    volume->Modified();
    volumeResolution = resolutionMm;
    volumeMm3 = ws.volumeMm3;
    volumeTriangles = ws.boundary.triangles.size();
}

void WorkspaceScene::setWorkspaceVisible(bool visible, double resolutionMm) {
    if (visible && d->volumeResolution != resolutionMm)
        d->rebuildVolume(resolutionMm);
    d->volumeActor->SetVisibility(visible);
}

bool WorkspaceScene::workspaceVisible() const {
    return d->volumeActor->GetVisibility();
}
std::size_t WorkspaceScene::workspaceTriangleCount() const {
    return d->volumeTriangles;
}
double WorkspaceScene::workspaceVolumeMm3() const {
    return d->volumeMm3;
}

void WorkspaceScene::setProfile(const RobotProfile& profile) {
    d->profile = profile;
    d->kin = std::make_unique<Kinematics>(profile);
    d->buildFixedParts();
    Drops home;
    for (int c = 0; c < kColumnCount; ++c)
        home[c] = profile.columns[c].minDropMm;
    if (!setDrops(home)) {
        const double h = profile.columns[0].heightMm;
        if (!setEffectorPosition(Eigen::Vector3d(0, 0, 0.5 * h)))
            throw std::invalid_argument("WorkspaceScene: profile has no pose to show");
    }
    d->xyZ = std::numeric_limits<double>::quiet_NaN();
    if (d->volumeActor->GetVisibility())
        d->rebuildVolume(d->volumeResolution);
    else
        d->volumeResolution = 0;
    if (d->xyVisible)
        d->rebuildXy();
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

void WorkspaceScene::setProgram(const Program& program) {
    bool hasPen = false;
    std::size_t moves = 0, homes = 0;
    for (const Step& s : program.steps) {
        hasPen = hasPen || s.kind == StepKind::PenDown || s.kind == StepKind::PenUp;
        moves += s.isMove() ? 1 : 0;
        homes += s.kind == StepKind::Home ? 1 : 0;
    }
    // Written through raw pointers into arrays sized up front: at a million segments the
    // per-call overhead of InsertNextPoint / SetValue is most of the build time.
    auto coords = Ptr<vtkFloatArray>::New();
    coords->SetNumberOfComponents(3);
    // Each move adds its end point; the start and each Home add one more before their next move.
    coords->SetNumberOfTuples(vtkIdType(moves + homes + 1));
    float* xyz = coords->GetPointer(0);
    auto offsets = Ptr<vtkIdTypeArray>::New();
    auto connectivity = Ptr<vtkIdTypeArray>::New();
    offsets->SetNumberOfValues(vtkIdType(moves + 1));
    connectivity->SetNumberOfValues(vtkIdType(2 * moves));
    vtkIdType* off = offsets->GetPointer(0);
    vtkIdType* conn = connectivity->GetPointer(0);
    d->pathColors->SetNumberOfTuples(vtkIdType(moves));
    unsigned char* rgb = d->pathColors->GetPointer(0);
    d->segmentStep.clear();
    d->segmentStep.reserve(moves);
    d->segmentKinds.clear();
    d->segmentKinds.reserve(moves);

    Eigen::Vector3d p = program.startMm;
    vtkIdType npoints = 0;
    vtkIdType last = -1; // index of the point equal to p, if it was pushed
    auto push = [&](const Eigen::Vector3d& v) {
        float* q = xyz + 3 * npoints;
        q[0] = float(v.x());
        q[1] = float(v.y());
        q[2] = float(v.z());
        return npoints++;
    };
    bool penDown = false;
    vtkIdType cell = 0;
    for (std::size_t i = 0; i < program.steps.size(); ++i) {
        const Step& s = program.steps[i];
        if (s.kind == StepKind::Home) {
            p = program.homeMm;
            last = -1;
            continue;
        }
        if (!s.isMove())
            continue;
        if (last < 0)
            last = push(p);
        const vtkIdType next = push(s.target);
        off[cell] = 2 * cell;
        conn[2 * cell] = last;
        conn[2 * cell + 1] = next;
        SegmentKind kind = SegmentKind::Travel;
        if (s.kind == StepKind::PenDown)
            penDown = true;
        else if (s.kind == StepKind::PenUp)
            penDown = false;
        else if (!s.rapid && (!hasPen || penDown))
            kind = SegmentKind::Draw;
        const Rgb& c = kind == SegmentKind::Draw ? sceneColors::drawPending : sceneColors::travelPending;
        std::copy(c.begin(), c.end(), rgb + 3 * cell);
        ++cell;
        d->segmentStep.push_back(std::uint32_t(i));
        d->segmentKinds.push_back(kind);
        p = s.target;
        last = next;
    }
    off[cell] = 2 * cell;
    coords->SetNumberOfTuples(npoints);
    auto points = Ptr<vtkPoints>::New();
    points->SetData(coords);
    auto lines = Ptr<vtkCellArray>::New();
    lines->SetData(offsets, connectivity);

    d->pathCoords = coords;
    d->pathConnectivity = connectivity;
    d->stepCount = program.steps.size();
    d->progress = 0;
    d->doneSegments = 0;
    d->lodBuilt = false;
    d->lodUseful = false;
    d->lodFirst.clear();
    d->lodKept.clear();
    d->lodCellOf.clear();
    d->lodActor->SetVisibility(false);
    d->partialActor->SetVisibility(false);
    d->setDoneUniform();
    d->pathColors->Modified();
    d->path->SetPoints(points);
    d->path->SetLines(lines);
    d->path->GetCellData()->SetScalars(d->pathColors);
    d->path->Modified();
    d->pathActor->SetVisibility(d->pathVisible && moves > 0);
    d->updateCurrent();
}

void WorkspaceScene::clearProgram() {
    setProgram(Program{});
}

void WorkspaceScene::setToolpathVisible(bool visible) {
    d->pathVisible = visible;
    d->pathActor->SetVisibility(visible && !d->segmentStep.empty());
    d->updateCurrent();
}

void WorkspaceScene::setProgress(std::size_t stepsDone) {
    stepsDone = std::min(stepsDone, d->stepCount);
    const auto it = std::lower_bound(d->segmentStep.begin(), d->segmentStep.end(), std::uint32_t(stepsDone));
    const std::size_t done = std::size_t(it - d->segmentStep.begin());
    d->progress = stepsDone;
    d->doneSegments = done;
    d->setDoneUniform();
    d->updateCurrent();
}

void WorkspaceScene::Impl::updateCurrent() {
    const std::size_t s = doneSegments;
    if (!pathVisible || s >= segmentStep.size() || segmentStep[s] != progress) {
        currentActor->SetVisibility(false);
        return;
    }
    vtkIdType npts = 0;
    const vtkIdType* ids = nullptr;
    path->GetLines()->GetCellAtId(vtkIdType(s), npts, ids);
    double a[3], b[3];
    path->GetPoints()->GetPoint(ids[0], a);
    path->GetPoints()->GetPoint(ids[1], b);
    current->GetPoints()->SetPoint(0, a);
    current->GetPoints()->SetPoint(1, b);
    current->GetPoints()->Modified();
    currentActor->SetVisibility(true);
}

void WorkspaceScene::Impl::buildLod() {
    const auto t0 = std::chrono::steady_clock::now();
    lodBuilt = true;
    lodUseful = false;
    lodFirst.clear();
    lodKept.clear();
    lodCellOf.clear();
    lodDone = 0;
    partialSegments = std::size_t(-1); // the overlay is rebuilt by updateLodProgress
    const std::size_t n = segmentStep.size();
    if (n == 0) {
        partialSegments = 0;
        lodToleranceMm = 0;
        lodBuildMs = 0;
        return;
    }
    const float* xyz = pathCoords->GetPointer(0);
    const vtkIdType* ids = pathConnectivity->GetPointer(0);
    double bb[6];
    path->GetPoints()->GetBounds(bb);
    const double diagonal = std::sqrt((bb[1] - bb[0]) * (bb[1] - bb[0]) + (bb[3] - bb[2]) * (bb[3] - bb[2]) +
                                      (bb[5] - bb[4]) * (bb[5] - bb[4]));
    double tol = std::max(kLodMinToleranceMm, kLodRelativeTolerance * diagonal);

    // Runs: connected segments (each starts at the previous one's end point) of one kind, at most
    // kLodMaxRun long. Connected segments have consecutive point ids, so a run of segments
    // [s, e] is the point range [ids[2s], ids[2s] + (e - s) + 1].
    std::vector<std::uint8_t> keep; // per point of the run
    std::vector<std::pair<vtkIdType, vtkIdType>> stack;
    std::vector<vtkIdType> kept; // point ids of the decimated path, two per segment
    std::vector<std::uint32_t> first;
    auto decimate = [&](double tolMm) {
        kept.clear();
        first.clear();
        const double tol2 = tolMm * tolMm;
        std::size_t s = 0;
        while (s < n) {
            std::size_t e = s;
            while (e + 1 < n && e + 1 - s < kLodMaxRun && ids[2 * (e + 1)] == ids[2 * e + 1] &&
                   segmentKinds[e + 1] == segmentKinds[s])
                ++e;
            const vtkIdType p0 = ids[2 * s];
            const vtkIdType count = vtkIdType(e - s) + 2; // points of the run
            keep.assign(std::size_t(count), 0);
            keep.front() = keep.back() = 1;
            // Douglas-Peucker: keep the point farthest from the chord while it is beyond tol.
            stack.clear();
            stack.emplace_back(0, count - 1);
            while (!stack.empty()) {
                const auto [i, j] = stack.back();
                stack.pop_back();
                if (j - i < 2)
                    continue;
                const float* a = xyz + 3 * (p0 + i);
                const float* c = xyz + 3 * (p0 + j);
                const double ab[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
                const double len2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
                double worst = -1;
                vtkIdType at = -1;
                for (vtkIdType k = i + 1; k < j; ++k) {
                    const float* q = xyz + 3 * (p0 + k);
                    const double aq[3] = {double(q[0]) - a[0], double(q[1]) - a[1], double(q[2]) - a[2]};
                    const double t =
                        len2 > 0 ? std::clamp((aq[0] * ab[0] + aq[1] * ab[1] + aq[2] * ab[2]) / len2, 0.0, 1.0) : 0.0;
                    const double dx = aq[0] - t * ab[0], dy = aq[1] - t * ab[1], dz = aq[2] - t * ab[2];
                    const double d2 = dx * dx + dy * dy + dz * dz;
                    if (d2 > worst) {
                        worst = d2;
                        at = k;
                    }
                }
                if (worst > tol2) {
                    keep[std::size_t(at)] = 1;
                    stack.emplace_back(i, at);
                    stack.emplace_back(at, j);
                }
            }
            vtkIdType prev = 0;
            for (vtkIdType k = 1; k < count; ++k) {
                if (!keep[std::size_t(k)])
                    continue;
                kept.push_back(p0 + prev);
                kept.push_back(p0 + k);
                first.push_back(std::uint32_t(s + std::size_t(prev)));
                prev = k;
            }
            s = e + 1;
        }
    };
    decimate(tol);
    for (int round = 0; round < 3 && first.size() > kLodBudget; ++round) {
        tol *= 4;
        decimate(tol);
    }
    lodToleranceMm = tol;
    lodFirst = first;
    const std::size_t runs = lodFirst.size();

    // Retraced segments (a job that draws the same lines again, as multi-pass jobs and the
    // benchmark's hatch do): of decimated segments with the same kind and the same end points
    // (either way round, quantised to the tolerance), only the last is drawn. In the full path
    // it is drawn over the earlier ones (the same line, later, and VTK's depth test is
    // GL_LEQUAL), so the frame shows its colour there anyway; dropping the others saves their
    // fragments, which is most of the cost on a software rasteriser.
    struct Key {
        std::int64_t v[7];
        bool operator==(const Key& o) const { return std::equal(v, v + 7, o.v); }
    };
    struct KeyHash {
        std::size_t operator()(const Key& k) const {
            std::uint64_t h = 1469598103934665603ull;
            for (std::int64_t x : k.v)
                h = (h ^ std::uint64_t(x)) * 1099511628211ull;
            return std::size_t(h);
        }
    };
    std::unordered_map<Key, std::uint32_t, KeyHash> lastCell;
    lastCell.reserve(runs);
    lodCellOf.assign(runs, 0);
    std::vector<std::uint32_t> drawnBy(runs); // decimated segment that draws j (itself or a retrace)
    for (std::size_t j = runs; j-- > 0;) {
        std::array<std::int64_t, 3> a{}, b{};
        for (int c = 0; c < 3; ++c) {
            a[std::size_t(c)] = std::llround(xyz[3 * kept[2 * j] + std::size_t(c)] / tol);
            b[std::size_t(c)] = std::llround(xyz[3 * kept[2 * j + 1] + std::size_t(c)] / tol);
        }
        if (b < a)
            std::swap(a, b);
        const Key key{{a[0], a[1], a[2], b[0], b[1], b[2], std::int64_t(segmentKinds[lodFirst[j]])}};
        const auto [it, added] = lastCell.try_emplace(key, std::uint32_t(j));
        drawnBy[j] = it->second;
    }
    lodKept.clear();
    for (std::size_t j = 0; j < runs; ++j)
        if (drawnBy[j] == j)
            lodKept.push_back(std::uint32_t(j));
    for (std::size_t j = 0; j < runs; ++j)
        lodCellOf[j] = std::uint32_t(std::lower_bound(lodKept.begin(), lodKept.end(), drawnBy[j]) - lodKept.begin());
    const std::size_t m = lodKept.size();

    // The decimated polydata: its own points (the kept vertices), one line cell per segment.
    auto lodCoords = Ptr<vtkFloatArray>::New();
    lodCoords->SetNumberOfComponents(3);
    lodCoords->SetNumberOfTuples(vtkIdType(2 * m));
    float* out = lodCoords->GetPointer(0);
    auto offsets = Ptr<vtkIdTypeArray>::New();
    auto connectivity = Ptr<vtkIdTypeArray>::New();
    offsets->SetNumberOfValues(vtkIdType(m + 1));
    connectivity->SetNumberOfValues(vtkIdType(2 * m));
    vtkIdType* off = offsets->GetPointer(0);
    vtkIdType* cn = connectivity->GetPointer(0);
    lodColors->SetNumberOfTuples(vtkIdType(m));
    unsigned char* rgb = lodColors->GetPointer(0);
    for (std::size_t c = 0; c < m; ++c) {
        const std::size_t j = lodKept[c];
        for (int k = 0; k < 2; ++k)
            std::copy_n(xyz + 3 * kept[2 * j + std::size_t(k)], 3, out + 6 * c + 3 * std::size_t(k));
        off[c] = vtkIdType(2 * c);
        cn[2 * c] = vtkIdType(2 * c);
        cn[2 * c + 1] = vtkIdType(2 * c + 1);
        const Rgb& col =
            segmentKinds[lodFirst[j]] == SegmentKind::Draw ? sceneColors::drawPending : sceneColors::travelPending;
        std::copy(col.begin(), col.end(), rgb + 3 * c);
    }
    off[m] = vtkIdType(2 * m);
    auto points = Ptr<vtkPoints>::New();
    points->SetData(lodCoords);
    auto lines = Ptr<vtkCellArray>::New();
    lines->SetData(offsets, connectivity);
    lodColors->Modified();
    lod->SetPoints(points);
    lod->SetLines(lines);
    lod->GetCellData()->SetScalars(lodColors);
    lod->Modified();
    lodUseful = 2 * m <= n;
    updateLodProgress();
    lodBuildMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void WorkspaceScene::Impl::updateLodProgress() {
    if (!lodBuilt)
        return;
    // The decimated segment holding the first segment not done: those before it are wholly done;
    // its own done part (if any) is drawn by the overlay.
    // Cells are in the order of their runs, so the cells wholly done are those of the runs before
    // it. When that run was dropped (retraced later), its retrace draws it, pending: no overlay.
    const std::size_t n = segmentStep.size();
    std::size_t j = lodFirst.size();
    std::size_t partialCount = 0;
    if (doneSegments < n && !lodFirst.empty()) {
        j = std::size_t(std::upper_bound(lodFirst.begin(), lodFirst.end(), std::uint32_t(doneSegments)) -
                        lodFirst.begin()) -
            1;
        partialCount = doneSegments - lodFirst[j];
    }
    lodDone = std::size_t(std::lower_bound(lodKept.begin(), lodKept.end(), std::uint32_t(j)) - lodKept.begin());
    if (lodDone >= lodKept.size() || lodKept[lodDone] != j)
        partialCount = 0;
    ui::setDoneUniform(lodActor, lodDone);
    if (partialCount == 0 && partialSegments == 0)
        return; // nothing drawn before, nothing now
    partialSegments = partialCount;
    auto pts = Ptr<vtkPoints>::New();
    auto lines = Ptr<vtkCellArray>::New();
    if (partialCount > 0) {
        // Along the decimated segment itself, from its start to where the done part ends (the
        // start of the first segment not done, projected onto it): the same line, so the same
        // pixels as the pending segment under it. (The original vertices would be no better: at
        // sub-pixel segment lengths they rasterise with gaps the pending colour shows through.)
        vtkIdType npts = 0;
        const vtkIdType* ids = nullptr;
        lod->GetLines()->GetCellAtId(vtkIdType(lodDone), npts, ids);
        double a[3], b[3], q[3];
        lod->GetPoints()->GetPoint(ids[0], a);
        lod->GetPoints()->GetPoint(ids[1], b);
        path->GetLines()->GetCellAtId(vtkIdType(doneSegments), npts, ids);
        path->GetPoints()->GetPoint(ids[0], q);
        const double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        const double len2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
        const double t =
            len2 > 0
                ? std::clamp(((q[0] - a[0]) * ab[0] + (q[1] - a[1]) * ab[1] + (q[2] - a[2]) * ab[2]) / len2, 0.0, 1.0)
                : 0.0;
        lodOverlayT = t;
        pts->SetNumberOfPoints(2);
        pts->SetPoint(0, a);
        pts->SetPoint(1, a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]);
        const vtkIdType line[2] = {0, 1};
        lines->InsertNextCell(2, line);
        const Rgb c = segmentKinds[lodFirst[j]] == SegmentKind::Draw ? sceneColors::drawDone : sceneColors::travelDone;
        setColor(partialActor, c, 1.0, 0.0);
    }
    partial->SetPoints(pts);
    partial->SetLines(lines);
    partial->Modified();
}

void WorkspaceScene::Impl::beforeRender() {
    vtkRenderWindow* window = renderer->GetRenderWindow();
    const bool interactive = window && window->GetDesiredUpdateRate() > kInteractiveRateAbove;
    const bool hasPath = pathVisible && !segmentStep.empty();
    bool useLod = hasPath && interactive && lodEnabled;
    if (useLod && !lodBuilt)
        buildLod();
    useLod = useLod && lodUseful;
    pathActor->SetVisibility(hasPath && !useLod);
    lodActor->SetVisibility(useLod);
    partialActor->SetVisibility(useLod && partialSegments > 0);
    lastDrawn = !hasPath ? PathDrawn::None : useLod ? PathDrawn::Decimated : PathDrawn::Full;
}

void WorkspaceScene::setLevelOfDetailEnabled(bool enabled) {
    d->lodEnabled = enabled;
}
bool WorkspaceScene::levelOfDetailEnabled() const {
    return d->lodEnabled;
}
WorkspaceScene::PathDrawn WorkspaceScene::lastPathDrawn() const {
    return d->lastDrawn;
}

std::size_t WorkspaceScene::buildLevelOfDetail() {
    if (!d->lodBuilt)
        d->buildLod();
    return d->lodKept.size();
}

bool WorkspaceScene::levelOfDetailUseful() const {
    return d->lodBuilt && d->lodUseful;
}
double WorkspaceScene::levelOfDetailToleranceMm() const {
    return d->lodToleranceMm;
}
double WorkspaceScene::levelOfDetailBuildMs() const {
    return d->lodBuildMs;
}

std::size_t WorkspaceScene::lodSegmentOf(std::size_t segment) const {
    if (!d->lodBuilt || segment >= d->segmentStep.size())
        throw std::out_of_range("WorkspaceScene::lodSegmentOf");
    const std::size_t run =
        std::size_t(std::upper_bound(d->lodFirst.begin(), d->lodFirst.end(), std::uint32_t(segment)) -
                    d->lodFirst.begin()) -
        1;
    return d->lodCellOf[run];
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> WorkspaceScene::lodSegmentEnds(std::size_t lodSegment) const {
    if (!d->lodBuilt || lodSegment >= d->lodKept.size())
        throw std::out_of_range("WorkspaceScene::lodSegmentEnds");
    vtkIdType npts = 0;
    const vtkIdType* ids = nullptr;
    d->lod->GetLines()->GetCellAtId(vtkIdType(lodSegment), npts, ids);
    double a[3], b[3];
    d->lod->GetPoints()->GetPoint(ids[0], a);
    d->lod->GetPoints()->GetPoint(ids[1], b);
    return {Eigen::Vector3d(a[0], a[1], a[2]), Eigen::Vector3d(b[0], b[1], b[2])};
}

Rgb WorkspaceScene::lodDrawnColor(std::size_t segment) const {
    const std::size_t c = lodSegmentOf(segment);
    Rgb cell{};
    d->lodColors->GetTypedTuple(vtkIdType(c), cell.data());
    int done = 0;
    d->lodActor->GetShaderProperty()->GetFragmentCustomUniforms()->GetUniformi("doneSegments", done);
    if (c < std::size_t(std::max(0, done)))
        return doneColorOf(cell);
    if (c != std::size_t(done) || d->partial->GetNumberOfCells() == 0)
        return cell;
    // The overlay lies over the first part of cell c: by index for the cell's own run, by where
    // the segment's middle projects onto the cell for a run it retraces.
    const std::size_t run = d->lodKept[c];
    bool covered = false;
    if (segment >= d->lodFirst[run] && (run + 1 == d->lodFirst.size() || segment < d->lodFirst[run + 1])) {
        covered = segment < d->lodFirst[run] + d->partialSegments;
    } else {
        const auto [a, b] = lodSegmentEnds(c);
        const auto [p, q] = segmentEnds(segment);
        const Eigen::Vector3d ab = b - a;
        const double t = ab.squaredNorm() > 0 ? (0.5 * (p + q) - a).dot(ab) / ab.squaredNorm() : 0.0;
        covered = t <= d->lodOverlayT;
    }
    if (!covered)
        return cell;
    const double* rgb = d->partialActor->GetProperty()->GetColor();
    return Rgb{std::uint8_t(std::lround(rgb[0] * 255)), std::uint8_t(std::lround(rgb[1] * 255)),
               std::uint8_t(std::lround(rgb[2] * 255))};
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> WorkspaceScene::segmentEnds(std::size_t segment) const {
    if (segment >= d->segmentStep.size())
        throw std::out_of_range("WorkspaceScene::segmentEnds");
    vtkIdType npts = 0;
    const vtkIdType* ids = nullptr;
    d->path->GetLines()->GetCellAtId(vtkIdType(segment), npts, ids);
    double a[3], b[3];
    d->path->GetPoints()->GetPoint(ids[0], a);
    d->path->GetPoints()->GetPoint(ids[1], b);
    return {Eigen::Vector3d(a[0], a[1], a[2]), Eigen::Vector3d(b[0], b[1], b[2])};
}

std::size_t WorkspaceScene::segmentCount() const {
    return d->segmentStep.size();
}
SegmentKind WorkspaceScene::segmentKind(std::size_t segment) const {
    return d->segmentKinds.at(segment);
}

Rgb WorkspaceScene::segmentColor(std::size_t segment) const {
    if (segment >= d->segmentStep.size())
        throw std::out_of_range("WorkspaceScene::segmentColor");
    return d->colorOf(segment);
}

std::optional<std::size_t> WorkspaceScene::currentSegment() const {
    if (!d->currentActor->GetVisibility())
        return std::nullopt;
    return d->doneSegments;
}

void WorkspaceScene::setXyRegionVisible(bool visible) {
    d->xyVisible = visible;
    if (visible && !(std::abs(d->effector.z() - d->xyZ) < 1.0))
        d->rebuildXy();
    d->xyActor->SetVisibility(visible);
    d->xyOutlineActor->SetVisibility(visible);
}

double WorkspaceScene::xyRegionAreaMm2() const {
    return d->xyAreaMm2;
}

bool WorkspaceScene::xyRegionVisible() const {
    return d->xyVisible;
}
std::size_t WorkspaceScene::xyRegionCellCount() const {
    return d->xyCells;
}
double WorkspaceScene::xyRegionZMm() const {
    return d->xyZ;
}

void WorkspaceScene::setView(View view) {
    vtkCamera* cam = d->renderer->GetActiveCamera();
    const double h =
        std::max({d->profile.columns[0].heightMm, d->profile.columns[1].heightMm, d->profile.columns[2].heightMm});
    const Eigen::Vector3d fp(0.5 * (d->bedBounds[0] + d->bedBounds[1]), 0.5 * (d->bedBounds[2] + d->bedBounds[3]),
                             0.45 * h);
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
    double bounds[6] = {
        d->bedBounds[0], d->bedBounds[1], d->bedBounds[2], d->bedBounds[3], d->profile.minZMm - kBedThicknessMm, h};
    d->renderer->ResetCamera(bounds);
    // ResetCamera leaves a wide margin (it fits the bounding sphere); come 15 % closer.
    d->renderer->GetActiveCamera()->Dolly(1.15);
    d->renderer->ResetCameraClippingRange();
}

std::array<double, 16> WorkspaceScene::actorMatrix(Part part, int column, int index) const {
    vtkActor* a = nullptr;
    switch (part) {
    case Part::Effector:
        a = d->effectorActor;
        break;
    case Part::Runner:
        a = d->runners.at(std::size_t(column));
        break;
    case Part::Column:
        a = d->columns.at(std::size_t(column));
        break;
    case Part::Link:
        a = d->links.at(std::size_t(column)).at(std::size_t(index));
        break;
    }
    vtkNew<vtkMatrix4x4> m;
    a->GetMatrix(m);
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
