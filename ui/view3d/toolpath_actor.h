// ToolpathActor: the toolpath in the 3D scene: the full path (one vtkPolyData, one line cell per
// move, per-cell kind colours, done/pending as a shader uniform), the current-segment highlight,
// and the level of detail drawn while the camera moves (ToolpathLod's cells as a second polydata
// with its own done uniform, plus the done overlay of the cell in progress). At the start of every
// frame it shows the full or the decimated path (see workspace_scene.h).
#pragma once

#include "ui/view3d/scene_actors.h"
#include "ui/view3d/toolpath_lod.h"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

class vtkActor;
class vtkCallbackCommand;
class vtkFloatArray;
class vtkIdTypeArray;
class vtkPolyData;
class vtkRenderer;
class vtkUnsignedCharArray;

namespace delta {
struct Program;
}

namespace delta::ui {

class ToolpathActor : ScenePart {
public:
    // Adds the (hidden) actors to `renderer` (which must outlive them) and observes its frames;
    // the destructor undoes both.
    explicit ToolpathActor(vtkRenderer* renderer);
    ~ToolpathActor();

    void setProgram(const Program& program);
    void setVisible(bool visible);
    void setProgress(std::size_t stepsDone);
    std::size_t segmentCount() const { return segmentStep_.size(); }
    SegmentKind segmentKind(std::size_t segment) const { return segmentKinds_.at(segment); }
    Rgb segmentColor(std::size_t segment) const;
    std::optional<std::size_t> currentSegment() const;
    std::pair<Eigen::Vector3d, Eigen::Vector3d> segmentEnds(std::size_t segment) const;

    void setLodEnabled(bool enabled) { lod_.enabled = enabled; }
    bool lodEnabled() const { return lod_.enabled; }
    WorkspaceScene::PathDrawn lastDrawn() const { return lastDrawn_; }
    std::size_t buildLod(); // if not built for this program; its cell count
    bool lodUseful() const { return lod_.built && lod_.useful; }
    double lodToleranceMm() const { return lod_.lod.toleranceMm(); }
    double lodBuildMs() const { return lod_.buildMs; }
    std::size_t lodSegmentOf(std::size_t segment) const;
    std::pair<Eigen::Vector3d, Eigen::Vector3d> lodSegmentEnds(std::size_t lodSegment) const;
    Rgb lodDrawnColor(std::size_t segment) const;

private:
    struct Counts;
    Counts countSteps(const Program& program) const;
    void fillPath(const Program& program, const Counts& counts);
    void resetProgress(std::size_t stepCount);
    PathView pathView() const;
    void setDoneUniforms();
    void updateCurrent();
    void rebuildLod();
    void uploadLod();
    void updateLodProgress();
    void setOverlay(const LodProgress& p);
    bool overlayCovers(std::size_t segment, std::size_t cell) const;
    void beforeRender();

    // The full path.
    Ptr<vtkPolyData> path_;
    Ptr<vtkFloatArray> pathCoords_; // the path's points and connectivity, as set
    Ptr<vtkIdTypeArray> pathConnectivity_;
    Ptr<vtkUnsignedCharArray> pathColors_;
    Ptr<vtkActor> pathActor_;
    Ptr<vtkPolyData> current_;
    Ptr<vtkActor> currentActor_;
    std::vector<std::uint32_t> segmentStep_; // step index of each segment
    std::vector<SegmentKind> segmentKinds_;
    std::size_t stepCount_ = 0;
    std::size_t progress_ = 0;
    std::size_t doneSegments_ = 0;
    bool visible_ = true;

    // The level of detail, built lazily per program.
    struct LodLayer {
        bool enabled = true;
        bool built = false;
        bool useful = false;
        double buildMs = 0;
        ToolpathLod lod;
        Ptr<vtkPolyData> data;
        Ptr<vtkUnsignedCharArray> colors;
        Ptr<vtkActor> actor;
    };
    LodLayer lod_;
    // The done part of the cell in progress (its run's first `partialSegments_` original segments),
    // drawn over it in the done colour from its start to `overlayEnd_` of its length.
    Ptr<vtkPolyData> partial_;
    Ptr<vtkActor> partialActor_;
    std::size_t partialSegments_ = 0;
    double overlayEnd_ = 0;
    WorkspaceScene::PathDrawn lastDrawn_ = WorkspaceScene::PathDrawn::None;
    Ptr<vtkCallbackCommand> startObserver_;
    unsigned long startObserverTag_ = 0;
};

} // namespace delta::ui
