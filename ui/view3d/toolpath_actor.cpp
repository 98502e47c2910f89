// ToolpathActor: the full toolpath, the current segment and the level of detail as VTK actors.
#include "ui/view3d/toolpath_actor.h"

#include "core/program/program.h"

#include <vtkActor.h>
#include <vtkCallbackCommand.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkFloatArray.h>
#include <vtkIdTypeArray.h>
#include <vtkMapper.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkShaderProperty.h>
#include <vtkUniforms.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace delta::ui {

static_assert(std::is_same_v<vtkIdType, PathPointId>, "ToolpathLod reads the path's VTK connectivity in place");

namespace {

// A frame is interactive when the render window's desired update rate is above this (VTK's
// interactor uses 15 frames/s moving and 0.0001 still; VtkWidget 30 and 0.0001).
constexpr double kInteractiveRateAbove = 1.0;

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
    Ptr<vtkActor> actor = makeRgbActor(data, ScalarsOn::Cells);
    actor->GetMapper()->ScalarVisibilityOn();
    actor->GetProperty()->SetAmbient(1.0);
    actor->GetProperty()->SetDiffuse(0.0);
    actor->GetProperty()->SetLineWidth(1.0);
    actor->GetProperty()->LightingOff();
    addDoneShader(actor);
    setDoneUniform(actor, 0);
    actor->SetVisibility(false);
    return actor;
}

// An empty polydata of lines with a per-cell RGB array named "state".
Ptr<vtkPolyData> makeColoredLines(Ptr<vtkUnsignedCharArray>& colors) {
    auto data = Ptr<vtkPolyData>::New();
    colors = Ptr<vtkUnsignedCharArray>::New();
    colors->SetNumberOfComponents(3);
    colors->SetName("state");
    data->SetPoints(Ptr<vtkPoints>::New());
    data->SetLines(Ptr<vtkCellArray>::New());
    data->GetCellData()->SetScalars(colors);
    return data;
}

const Rgb& pendingColorOf(SegmentKind kind) {
    return kind == SegmentKind::Draw ? sceneColors::drawPending : sceneColors::travelPending;
}

Rgb doneColorOf(const Rgb& pending) {
    return pending == sceneColors::drawPending ? sceneColors::drawDone : sceneColors::travelDone;
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> cellEnds(vtkPolyData* data, std::size_t cell) {
    vtkIdType npts = 0;
    const vtkIdType* ids = nullptr;
    data->GetLines()->GetCellAtId(vtkIdType(cell), npts, ids);
    double a[3], b[3];
    data->GetPoints()->GetPoint(ids[0], a);
    data->GetPoints()->GetPoint(ids[1], b);
    return {Eigen::Vector3d(a[0], a[1], a[2]), Eigen::Vector3d(b[0], b[1], b[2])};
}

} // namespace

ToolpathActor::ToolpathActor(vtkRenderer* renderer) : ScenePart(renderer) {
    path_ = makeColoredLines(pathColors_);
    pathActor_ = makePathActor(path_);
    setDoneUniforms();
    renderer->AddActor(pathActor_);

    lod_.data = makeColoredLines(lod_.colors);
    lod_.actor = makePathActor(lod_.data);
    renderer->AddActor(lod_.actor);
    partial_ = Ptr<vtkPolyData>::New();
    partial_->SetPoints(Ptr<vtkPoints>::New());
    partial_->SetLines(Ptr<vtkCellArray>::New());
    partialActor_ = makeActor(partial_);
    partialActor_->GetProperty()->SetLineWidth(1.0);
    partialActor_->GetProperty()->LightingOff();
    // It lies along the decimated segment (the same line): pulled towards the camera by a small
    // depth bias, or the pending segment under it wins the depth test on most of its pixels.
    partialActor_->GetShaderProperty()->AddVertexShaderReplacement(
        "//VTK::PositionVC::Impl", true, "//VTK::PositionVC::Impl\n  gl_Position.z -= 1e-4 * gl_Position.w;\n", false);
    partialActor_->SetVisibility(false);
    renderer->AddActor(partialActor_);

    // Chooses the full or the decimated path at the start of every frame.
    startObserver_ = Ptr<vtkCallbackCommand>::New();
    startObserver_->SetClientData(this);
    startObserver_->SetCallback(
        [](vtkObject*, unsigned long, void* self, void*) { static_cast<ToolpathActor*>(self)->beforeRender(); });
    startObserverTag_ = renderer->AddObserver(vtkCommand::StartEvent, startObserver_);

    current_ = Ptr<vtkPolyData>::New();
    auto pts = Ptr<vtkPoints>::New();
    pts->SetNumberOfPoints(2);
    pts->SetPoint(0, 0, 0, 0);
    pts->SetPoint(1, 0, 0, 0);
    current_->SetPoints(pts);
    auto lines = Ptr<vtkCellArray>::New();
    const vtkIdType ids[2] = {0, 1};
    lines->InsertNextCell(2, ids);
    current_->SetLines(lines);
    currentActor_ = makeLineActor(current_, sceneColors::currentSegment, 5.0);
    currentActor_->SetVisibility(false);
    renderer->AddActor(currentActor_);
}

ToolpathActor::~ToolpathActor() {
    renderer_->RemoveObserver(startObserverTag_);
    for (vtkActor* a : {pathActor_.Get(), lod_.actor.Get(), partialActor_.Get(), currentActor_.Get()})
        renderer_->RemoveActor(a);
}

// ---- the full path -------------------------------------------------------------------------------

struct ToolpathActor::Counts {
    bool hasPen = false;
    std::size_t moves = 0, homes = 0;
};

ToolpathActor::Counts ToolpathActor::countSteps(const Program& program) const {
    Counts n;
    for (const Step& s : program.steps) {
        n.hasPen = n.hasPen || s.kind == StepKind::PenDown || s.kind == StepKind::PenUp;
        n.moves += s.isMove() ? 1 : 0;
        n.homes += s.kind == StepKind::Home ? 1 : 0;
    }
    return n;
}

void ToolpathActor::setProgram(const Program& program) {
    fillPath(program, countSteps(program));
    resetProgress(program.steps.size());
    pathColors_->Modified();
    path_->GetCellData()->SetScalars(pathColors_);
    path_->Modified();
    pathActor_->SetVisibility(visible_ && !segmentStep_.empty());
    updateCurrent();
}

// One segment per move step, from where the effector is before the step to its target; drawing
// when a feed move with the pen down (or, in programs without pen steps, any feed move).
void ToolpathActor::fillPath(const Program& program, const Counts& counts) {
    // Written through raw pointers into arrays sized up front: at a million segments the
    // per-call overhead of InsertNextPoint / SetValue is most of the build time.
    auto coords = Ptr<vtkFloatArray>::New();
    coords->SetNumberOfComponents(3);
    // Each move adds its end point; the start and each Home add one more before their next move.
    coords->SetNumberOfTuples(vtkIdType(counts.moves + counts.homes + 1));
    float* xyz = coords->GetPointer(0);
    auto offsets = Ptr<vtkIdTypeArray>::New();
    auto connectivity = Ptr<vtkIdTypeArray>::New();
    offsets->SetNumberOfValues(vtkIdType(counts.moves + 1));
    connectivity->SetNumberOfValues(vtkIdType(2 * counts.moves));
    vtkIdType* off = offsets->GetPointer(0);
    vtkIdType* conn = connectivity->GetPointer(0);
    pathColors_->SetNumberOfTuples(vtkIdType(counts.moves));
    unsigned char* rgb = pathColors_->GetPointer(0);
    segmentStep_.clear();
    segmentStep_.reserve(counts.moves);
    segmentKinds_.clear();
    segmentKinds_.reserve(counts.moves);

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
        if (s.kind == StepKind::PenDown || s.kind == StepKind::PenUp)
            penDown = s.kind == StepKind::PenDown;
        const bool draws =
            s.kind != StepKind::PenDown && s.kind != StepKind::PenUp && !s.rapid && (!counts.hasPen || penDown);
        const SegmentKind kind = draws ? SegmentKind::Draw : SegmentKind::Travel;
        const Rgb& c = pendingColorOf(kind);
        std::copy(c.begin(), c.end(), rgb + 3 * cell);
        ++cell;
        segmentStep_.push_back(std::uint32_t(i));
        segmentKinds_.push_back(kind);
        p = s.target;
        last = next;
    }
    off[cell] = 2 * cell;
    coords->SetNumberOfTuples(npoints);
    auto points = Ptr<vtkPoints>::New();
    points->SetData(coords);
    auto lines = Ptr<vtkCellArray>::New();
    lines->SetData(offsets, connectivity);
    pathCoords_ = coords;
    pathConnectivity_ = connectivity;
    path_->SetPoints(points);
    path_->SetLines(lines);
}

void ToolpathActor::resetProgress(std::size_t stepCount) {
    stepCount_ = stepCount;
    progress_ = 0;
    doneSegments_ = 0;
    lod_.built = false;
    lod_.useful = false;
    lod_.lod = ToolpathLod();
    lod_.actor->SetVisibility(false);
    partialActor_->SetVisibility(false);
    setDoneUniforms();
}

void ToolpathActor::setVisible(bool visible) {
    visible_ = visible;
    pathActor_->SetVisibility(visible && !segmentStep_.empty());
    updateCurrent();
}

void ToolpathActor::setProgress(std::size_t stepsDone) {
    stepsDone = std::min(stepsDone, stepCount_);
    const auto it = std::lower_bound(segmentStep_.begin(), segmentStep_.end(), std::uint32_t(stepsDone));
    progress_ = stepsDone;
    doneSegments_ = std::size_t(it - segmentStep_.begin());
    setDoneUniforms();
    updateCurrent();
}

// Done/pending colouring costs one uniform: the data (points, cells, the per-cell kind colours) is
// uploaded once per program, never on progress.
void ToolpathActor::setDoneUniforms() {
    setDoneUniform(pathActor_, doneSegments_);
    updateLodProgress();
}

void ToolpathActor::updateCurrent() {
    const std::size_t s = doneSegments_;
    if (!visible_ || s >= segmentStep_.size() || segmentStep_[s] != progress_) {
        currentActor_->SetVisibility(false);
        return;
    }
    const auto [a, b] = cellEnds(path_, s);
    current_->GetPoints()->SetPoint(0, a.data());
    current_->GetPoints()->SetPoint(1, b.data());
    current_->GetPoints()->Modified();
    currentActor_->SetVisibility(true);
}

Rgb ToolpathActor::segmentColor(std::size_t segment) const {
    if (segment >= segmentStep_.size())
        throw std::out_of_range("WorkspaceScene::segmentColor");
    const bool done = segment < doneSegments_;
    if (segmentKinds_[segment] == SegmentKind::Draw)
        return done ? sceneColors::drawDone : sceneColors::drawPending;
    return done ? sceneColors::travelDone : sceneColors::travelPending;
}

std::optional<std::size_t> ToolpathActor::currentSegment() const {
    if (!currentActor_->GetVisibility())
        return std::nullopt;
    return doneSegments_;
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> ToolpathActor::segmentEnds(std::size_t segment) const {
    if (segment >= segmentStep_.size())
        throw std::out_of_range("WorkspaceScene::segmentEnds");
    return cellEnds(path_, segment);
}

// ---- the level of detail -------------------------------------------------------------------------

PathView ToolpathActor::pathView() const {
    const std::size_t n = segmentStep_.size();
    if (n == 0)
        return {};
    return PathView{
        std::span<const float>(pathCoords_->GetPointer(0), std::size_t(3 * pathCoords_->GetNumberOfTuples())),
        std::span<const PathPointId>(pathConnectivity_->GetPointer(0), 2 * n), segmentKinds_, std::nullopt};
}

std::size_t ToolpathActor::buildLod() {
    if (!lod_.built)
        rebuildLod();
    return lod_.lod.cellCount();
}

void ToolpathActor::rebuildLod() {
    const auto t0 = std::chrono::steady_clock::now();
    lod_.built = true;
    lod_.useful = false;
    partialSegments_ = std::size_t(-1); // the overlay is rebuilt by updateLodProgress
    PathView view = pathView();
    if (!segmentStep_.empty()) {
        double bb[6];
        path_->GetPoints()->GetBounds(bb);
        view.diagonalMm = std::sqrt((bb[1] - bb[0]) * (bb[1] - bb[0]) + (bb[3] - bb[2]) * (bb[3] - bb[2]) +
                                    (bb[5] - bb[4]) * (bb[5] - bb[4]));
    }
    lod_.lod = ToolpathLod(view);
    if (segmentStep_.empty()) {
        partialSegments_ = 0;
        lod_.buildMs = 0;
        return;
    }
    uploadLod();
    lod_.useful = 2 * lod_.lod.cellCount() <= segmentStep_.size();
    updateLodProgress();
    lod_.buildMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The decimated polydata: its own points (the cells' end points), one line cell per cell.
void ToolpathActor::uploadLod() {
    const std::size_t m = lod_.lod.cellCount();
    const float* xyz = pathCoords_->GetPointer(0);
    auto coords = Ptr<vtkFloatArray>::New();
    coords->SetNumberOfComponents(3);
    coords->SetNumberOfTuples(vtkIdType(2 * m));
    float* out = coords->GetPointer(0);
    auto offsets = Ptr<vtkIdTypeArray>::New();
    auto connectivity = Ptr<vtkIdTypeArray>::New();
    offsets->SetNumberOfValues(vtkIdType(m + 1));
    connectivity->SetNumberOfValues(vtkIdType(2 * m));
    vtkIdType* off = offsets->GetPointer(0);
    vtkIdType* cn = connectivity->GetPointer(0);
    lod_.colors->SetNumberOfTuples(vtkIdType(m));
    unsigned char* rgb = lod_.colors->GetPointer(0);
    for (std::size_t c = 0; c < m; ++c) {
        std::copy_n(xyz + 3 * lod_.lod.cellStart(c), 3, out + 6 * c);
        std::copy_n(xyz + 3 * lod_.lod.cellEnd(c), 3, out + 6 * c + 3);
        off[c] = vtkIdType(2 * c);
        cn[2 * c] = vtkIdType(2 * c);
        cn[2 * c + 1] = vtkIdType(2 * c + 1);
        const Rgb& col = pendingColorOf(lod_.lod.cellKind(c));
        std::copy(col.begin(), col.end(), rgb + 3 * c);
    }
    off[m] = vtkIdType(2 * m);
    auto points = Ptr<vtkPoints>::New();
    points->SetData(coords);
    auto lines = Ptr<vtkCellArray>::New();
    lines->SetData(offsets, connectivity);
    lod_.colors->Modified();
    lod_.data->SetPoints(points);
    lod_.data->SetLines(lines);
    lod_.data->GetCellData()->SetScalars(lod_.colors);
    lod_.data->Modified();
}

void ToolpathActor::updateLodProgress() {
    if (!lod_.built)
        return;
    const LodProgress p = lod_.lod.progress(pathView(), doneSegments_);
    setDoneUniform(lod_.actor, p.doneCells);
    if (p.partialSegments == 0 && partialSegments_ == 0)
        return; // nothing drawn before, nothing now
    partialSegments_ = p.partialSegments;
    setOverlay(p);
}

// Along the decimated segment itself, from its start to where the done part ends: the same line,
// so the same pixels as the pending segment under it. (The original vertices would be no better:
// at sub-pixel segment lengths they rasterise with gaps the pending colour shows through.)
void ToolpathActor::setOverlay(const LodProgress& p) {
    auto pts = Ptr<vtkPoints>::New();
    auto lines = Ptr<vtkCellArray>::New();
    if (p.partialSegments > 0) {
        const auto [a, b] = cellEnds(lod_.data, p.doneCells);
        const Eigen::Vector3d end = a + p.overlayEnd * (b - a);
        overlayEnd_ = p.overlayEnd;
        pts->SetNumberOfPoints(2);
        pts->SetPoint(0, a.data());
        pts->SetPoint(1, end.data());
        const vtkIdType line[2] = {0, 1};
        lines->InsertNextCell(2, line);
        setColor(partialActor_, doneColorOf(pendingColorOf(lod_.lod.cellKind(p.doneCells))), 1.0, 0.0);
    }
    partial_->SetPoints(pts);
    partial_->SetLines(lines);
    partial_->Modified();
}

void ToolpathActor::beforeRender() {
    vtkRenderWindow* window = renderer_->GetRenderWindow();
    const bool interactive = window && window->GetDesiredUpdateRate() > kInteractiveRateAbove;
    const bool hasPath = visible_ && !segmentStep_.empty();
    bool useLod = hasPath && interactive && lod_.enabled;
    if (useLod && !lod_.built)
        rebuildLod();
    useLod = useLod && lod_.useful;
    pathActor_->SetVisibility(hasPath && !useLod);
    lod_.actor->SetVisibility(useLod);
    partialActor_->SetVisibility(useLod && partialSegments_ > 0);
    using PathDrawn = WorkspaceScene::PathDrawn;
    lastDrawn_ = !hasPath ? PathDrawn::None : useLod ? PathDrawn::Decimated : PathDrawn::Full;
}

// ---- the level of detail, read back from its own VTK data (for tests) ---------------------------

std::size_t ToolpathActor::lodSegmentOf(std::size_t segment) const {
    if (!lod_.built || segment >= segmentStep_.size())
        throw std::out_of_range("WorkspaceScene::lodSegmentOf");
    return lod_.lod.cellOf(segment);
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> ToolpathActor::lodSegmentEnds(std::size_t lodSegment) const {
    if (!lod_.built || lodSegment >= lod_.lod.cellCount())
        throw std::out_of_range("WorkspaceScene::lodSegmentEnds");
    return cellEnds(lod_.data, lodSegment);
}

Rgb ToolpathActor::lodDrawnColor(std::size_t segment) const {
    const std::size_t c = lodSegmentOf(segment);
    Rgb cell{};
    lod_.colors->GetTypedTuple(vtkIdType(c), cell.data());
    int done = 0;
    lod_.actor->GetShaderProperty()->GetFragmentCustomUniforms()->GetUniformi("doneSegments", done);
    if (c < std::size_t(std::max(0, done)))
        return doneColorOf(cell);
    if (c != std::size_t(done) || partial_->GetNumberOfCells() == 0 || !overlayCovers(segment, c))
        return cell;
    const double* rgb = partialActor_->GetProperty()->GetColor();
    return Rgb{std::uint8_t(std::lround(rgb[0] * 255)), std::uint8_t(std::lround(rgb[1] * 255)),
               std::uint8_t(std::lround(rgb[2] * 255))};
}

// The overlay lies over the first part of cell c: by index for the cell's own run, by where the
// segment's middle projects onto the cell for a run it retraces.
bool ToolpathActor::overlayCovers(std::size_t segment, std::size_t cell) const {
    const std::size_t run = lod_.lod.runOfCell(cell);
    if (segment >= lod_.lod.firstSegmentOfRun(run) && segment < lod_.lod.endSegmentOfRun(run))
        return segment < lod_.lod.firstSegmentOfRun(run) + partialSegments_;
    const auto [a, b] = lodSegmentEnds(cell);
    const auto [p, q] = segmentEnds(segment);
    const Eigen::Vector3d ab = b - a;
    const double t = ab.squaredNorm() > 0 ? (0.5 * (p + q) - a).dot(ab) / ab.squaredNorm() : 0.0;
    return t <= overlayEnd_;
}

} // namespace delta::ui
