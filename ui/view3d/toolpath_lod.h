// ToolpathLod: the level of detail of the 3D view's toolpath, as plain data (no VTK, no Qt), so it is
// tested without a display.
//
// A path is points (x, y, z floats, three per point) and segments (two point indices each, start and
// end) of a kind each. The decimated path: runs of connected segments (each starts at the previous
// one's end point) of one kind, at most `maxRun` long, simplified by Douglas-Peucker within a
// tolerance (a fraction of the path's bounding-box diagonal, raised ×4 up to three times while
// there are more than `budget` decimated segments); each decimated segment ("run" below) starts at
// an original segment. Of runs that are retraced (same kind, same end points either way round,
// quantised to the tolerance) only the last one has a cell: the full path draws it over the
// earlier ones anyway. Progress maps from the full path (segments done) to the decimated one
// (cells wholly done, and the done part of the cell in progress).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace delta::ui {

// How a toolpath segment is drawn.
enum class SegmentKind : std::uint8_t { Draw, Travel };

// Point indices as the scene's VTK arrays hold them (vtkIdType is a 64-bit long long there).
using PathPointId = long long;

// A path as the scene holds it; the spans must outlive the calls that take it.
struct PathView {
    std::span<const float> xyz;              // three per point
    std::span<const PathPointId> segmentIds; // two per segment: start point, end point
    std::span<const SegmentKind> kinds;      // one per segment
    // The points' bounding-box diagonal [mm] where the caller has it (VTK caches its points'
    // bounds); otherwise computed from `xyz`.
    std::optional<double> diagonalMm;
    std::size_t segmentCount() const { return kinds.size(); }
};

struct LodLimits {
    double relativeTolerance = 1e-3; // of the bounding-box diagonal
    double minToleranceMm = 1e-3;
    std::size_t maxRun = 256;    // original segments per decimated one
    std::size_t budget = 100000; // decimated segments above which the tolerance is raised
    int maxToleranceRaises = 3;  // ×4 each
};

// Where progress on the full path leaves the decimated one.
struct LodProgress {
    std::size_t doneCells = 0;       // cells wholly done (the decimated path's done uniform)
    std::size_t partialSegments = 0; // done original segments of cell `doneCells` (0: no overlay)
    std::size_t run = 0;             // the run holding the first segment not done (runCount() when all done)
    double overlayEnd = 0;           // the overlay covers cell `doneCells` from its start to this fraction
};

class ToolpathLod {
public:
    ToolpathLod() = default;
    // Decimates `path` (an empty path gives an empty level of detail with tolerance 0).
    ToolpathLod(const PathView& path, const LodLimits& limits = {});

    double toleranceMm() const { return tolerance_; }
    std::size_t runCount() const { return first_.size(); }
    std::size_t cellCount() const { return kept_.size(); }
    // The run a segment lies in, the cell that draws it (its run's own, or a later retrace's).
    std::size_t runOf(std::size_t segment) const;
    std::size_t cellOf(std::size_t segment) const { return cellOfRun_[runOf(segment)]; }
    std::size_t firstSegmentOfRun(std::size_t run) const { return first_[run]; }
    // One past the last segment of a run.
    std::size_t endSegmentOfRun(std::size_t run) const;
    std::size_t runOfCell(std::size_t cell) const { return kept_[cell]; }
    SegmentKind cellKind(std::size_t cell) const { return cellKinds_[cell]; }
    // A cell's start and end point indices in the path's points.
    PathPointId cellStart(std::size_t cell) const { return runPoints_[2 * kept_[cell]]; }
    PathPointId cellEnd(std::size_t cell) const { return runPoints_[2 * kept_[cell] + 1]; }

    // With segments [0, doneSegments) done on the full path (doneSegments <= its segment count).
    LodProgress progress(const PathView& path, std::size_t doneSegments) const;

private:
    void decimate(const PathView& path, const LodLimits& limits, double toleranceMm);
    void dropRetraces(const PathView& path);

    double tolerance_ = 0;
    std::size_t segmentCount_ = 0;
    std::vector<PathPointId> runPoints_;   // two point ids per run
    std::vector<std::uint32_t> first_;     // first original segment of each run, ascending
    std::vector<std::uint32_t> cellOfRun_; // per run: the cell that draws it
    std::vector<std::uint32_t> kept_;      // the runs that have a cell, ascending (cell c is run kept_[c])
    std::vector<SegmentKind> cellKinds_;   // per cell
};

} // namespace delta::ui
