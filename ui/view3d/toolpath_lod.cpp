// ToolpathLod: Douglas-Peucker decimation of a toolpath's runs, retraces kept once, progress mapping.
#include "ui/view3d/toolpath_lod.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>
#include <utility>

namespace delta::ui {

namespace {

double boundingDiagonal(std::span<const float> xyz) {
    double lo[3] = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                    std::numeric_limits<double>::max()};
    double hi[3] = {std::numeric_limits<double>::lowest(), std::numeric_limits<double>::lowest(),
                    std::numeric_limits<double>::lowest()};
    for (std::size_t i = 0; i + 2 < xyz.size(); i += 3)
        for (std::size_t c = 0; c < 3; ++c) {
            lo[c] = std::min(lo[c], double(xyz[i + c]));
            hi[c] = std::max(hi[c], double(xyz[i + c]));
        }
    if (xyz.size() < 3)
        return 0;
    return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                     (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

// Douglas-Peucker on the points [p0, p0 + count): marks in `keep` (size count, ends set) the points
// farthest from their chord while they are beyond sqrt(tol2).
void douglasPeucker(const float* xyz, PathPointId p0, PathPointId count, double tol2, std::vector<std::uint8_t>& keep,
                    std::vector<std::pair<PathPointId, PathPointId>>& stack) {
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
        PathPointId at = -1;
        for (PathPointId k = i + 1; k < j; ++k) {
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
}

// A decimated segment's identity for retrace detection: its end points quantised to the tolerance
// (the smaller first) and its kind.
struct RetraceKey {
    std::int64_t v[7];
    bool operator==(const RetraceKey& o) const { return std::equal(v, v + 7, o.v); }
};
struct RetraceKeyHash {
    std::size_t operator()(const RetraceKey& k) const {
        std::uint64_t h = 1469598103934665603ull; // FNV-1a
        for (std::int64_t x : k.v)
            h = (h ^ std::uint64_t(x)) * 1099511628211ull;
        return std::size_t(h);
    }
};

} // namespace

ToolpathLod::ToolpathLod(const PathView& path, const LodLimits& limits) : segmentCount_(path.segmentCount()) {
    if (path.segmentIds.size() != 2 * segmentCount_)
        throw std::invalid_argument("ToolpathLod: two point ids per segment expected");
    if (segmentCount_ == 0)
        return;
    double tol = std::max(limits.minToleranceMm,
                          limits.relativeTolerance * (path.diagonalMm ? *path.diagonalMm : boundingDiagonal(path.xyz)));
    decimate(path, limits, tol);
    for (int round = 0; round < limits.maxToleranceRaises && first_.size() > limits.budget; ++round) {
        tol *= 4;
        decimate(path, limits, tol);
    }
    tolerance_ = tol;
    dropRetraces(path);
}

void ToolpathLod::decimate(const PathView& path, const LodLimits& limits, double toleranceMm) {
    // Connected segments have consecutive point ids, so a run of segments [s, e] is the point
    // range [ids[2s], ids[2s] + (e - s) + 1].
    const PathPointId* ids = path.segmentIds.data();
    const std::size_t n = segmentCount_;
    std::vector<std::uint8_t> keep; // per point of the run
    std::vector<std::pair<PathPointId, PathPointId>> stack;
    runPoints_.clear();
    first_.clear();
    std::size_t s = 0;
    while (s < n) {
        std::size_t e = s;
        while (e + 1 < n && e + 1 - s < limits.maxRun && ids[2 * (e + 1)] == ids[2 * e + 1] &&
               path.kinds[e + 1] == path.kinds[s])
            ++e;
        const PathPointId p0 = ids[2 * s];
        const PathPointId count = PathPointId(e - s) + 2; // points of the run
        keep.assign(std::size_t(count), 0);
        keep.front() = keep.back() = 1;
        douglasPeucker(path.xyz.data(), p0, count, toleranceMm * toleranceMm, keep, stack);
        PathPointId prev = 0;
        for (PathPointId k = 1; k < count; ++k) {
            if (!keep[std::size_t(k)])
                continue;
            runPoints_.push_back(p0 + prev);
            runPoints_.push_back(p0 + k);
            first_.push_back(std::uint32_t(s + std::size_t(prev)));
            prev = k;
        }
        s = e + 1;
    }
}

void ToolpathLod::dropRetraces(const PathView& path) {
    // Retraced segments (a job that draws the same lines again, as multi-pass jobs and the
    // benchmark's hatch do): of runs with the same kind and the same end points (either way round,
    // quantised to the tolerance), only the last is drawn. In the full path it is drawn over the
    // earlier ones (the same line, later, and VTK's depth test is GL_LEQUAL), so the frame shows
    // its colour there anyway; dropping the others saves their fragments, which is most of the
    // cost on a software rasteriser.
    const float* xyz = path.xyz.data();
    const std::size_t runs = first_.size();
    std::unordered_map<RetraceKey, std::uint32_t, RetraceKeyHash> lastRun;
    lastRun.reserve(runs);
    std::vector<std::uint32_t> drawnBy(runs); // the run that draws j (itself or a retrace)
    for (std::size_t j = runs; j-- > 0;) {
        std::array<std::int64_t, 3> a{}, b{};
        for (std::size_t c = 0; c < 3; ++c) {
            a[c] = std::llround(xyz[3 * runPoints_[2 * j] + PathPointId(c)] / tolerance_);
            b[c] = std::llround(xyz[3 * runPoints_[2 * j + 1] + PathPointId(c)] / tolerance_);
        }
        if (b < a)
            std::swap(a, b);
        const RetraceKey key{{a[0], a[1], a[2], b[0], b[1], b[2], std::int64_t(path.kinds[first_[j]])}};
        drawnBy[j] = lastRun.try_emplace(key, std::uint32_t(j)).first->second;
    }
    kept_.clear();
    cellKinds_.clear();
    for (std::size_t j = 0; j < runs; ++j)
        if (drawnBy[j] == j) {
            kept_.push_back(std::uint32_t(j));
            cellKinds_.push_back(path.kinds[first_[j]]);
        }
    cellOfRun_.assign(runs, 0);
    for (std::size_t j = 0; j < runs; ++j)
        cellOfRun_[j] = std::uint32_t(std::lower_bound(kept_.begin(), kept_.end(), drawnBy[j]) - kept_.begin());
}

std::size_t ToolpathLod::runOf(std::size_t segment) const {
    if (segment >= segmentCount_)
        throw std::out_of_range("ToolpathLod::runOf");
    return std::size_t(std::upper_bound(first_.begin(), first_.end(), std::uint32_t(segment)) - first_.begin()) - 1;
}

std::size_t ToolpathLod::endSegmentOfRun(std::size_t run) const {
    return run + 1 < first_.size() ? first_[run + 1] : segmentCount_;
}

LodProgress ToolpathLod::progress(const PathView& path, std::size_t doneSegments) const {
    // The run holding the first segment not done: the cells of the runs before it are wholly done
    // (cells are in the order of their runs); its own done part (if any) is drawn by the overlay.
    // When that run was dropped (retraced later), its retrace draws it, pending: no overlay.
    LodProgress out;
    out.run = first_.size();
    if (doneSegments < segmentCount_ && !first_.empty()) {
        out.run = runOf(doneSegments);
        out.partialSegments = doneSegments - first_[out.run];
    }
    out.doneCells = std::size_t(std::lower_bound(kept_.begin(), kept_.end(), std::uint32_t(out.run)) - kept_.begin());
    if (out.doneCells >= kept_.size() || kept_[out.doneCells] != out.run)
        out.partialSegments = 0;
    if (out.partialSegments == 0)
        return out;
    // Along the cell itself, from its start to where the done part ends: the start of the first
    // segment not done, projected onto it.
    const float* a = path.xyz.data() + 3 * cellStart(out.doneCells);
    const float* b = path.xyz.data() + 3 * cellEnd(out.doneCells);
    const float* q = path.xyz.data() + 3 * path.segmentIds[2 * doneSegments];
    const double ab[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
    const double len2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
    out.overlayEnd = len2 > 0 ? std::clamp(((double(q[0]) - a[0]) * ab[0] + (double(q[1]) - a[1]) * ab[1] +
                                            (double(q[2]) - a[2]) * ab[2]) /
                                               len2,
                                           0.0, 1.0)
                              : 0.0;
    return out;
}

} // namespace delta::ui
