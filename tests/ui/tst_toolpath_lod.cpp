// Tests of the 3D view's level of detail as plain data (ui/view3d/toolpath_lod.h), without a display: decimation
// within the tolerance, runs split at kind changes, breaks and the run limit, retraces kept once, the tolerance
// raised over budget, and the progress mapping from the full path to the decimated one, on synthetic paths with
// known answers.
#include "ui/view3d/toolpath_lod.h"

#include <QtTest>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

using delta::ui::LodLimits;
using delta::ui::LodProgress;
using delta::ui::PathPointId;
using delta::ui::PathView;
using delta::ui::SegmentKind;
using delta::ui::ToolpathLod;

namespace {

// A path built as the scene builds it: consecutive moves share their point; a break starts a new point.
struct Path {
    std::vector<float> xyz;
    std::vector<PathPointId> ids;
    std::vector<SegmentKind> kinds;
    PathPointId last = -1;

    PathPointId push(const Eigen::Vector3d& p) {
        xyz.insert(xyz.end(), {float(p.x()), float(p.y()), float(p.z())});
        return PathPointId(xyz.size() / 3 - 1);
    }
    void start(const Eigen::Vector3d& p) { last = push(p); }
    void moveTo(const Eigen::Vector3d& p, SegmentKind kind = SegmentKind::Draw) {
        const PathPointId next = push(p);
        ids.insert(ids.end(), {last, next});
        kinds.push_back(kind);
        last = next;
    }
    PathView view() const { return PathView{xyz, ids, kinds, std::nullopt}; }
    std::size_t size() const { return kinds.size(); }
    Eigen::Vector3d point(PathPointId i) const {
        return {xyz[std::size_t(3 * i)], xyz[std::size_t(3 * i + 1)], xyz[std::size_t(3 * i + 2)]};
    }
};

double distanceToSegment(const Eigen::Vector3d& q, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const Eigen::Vector3d ab = b - a;
    const double t = ab.squaredNorm() > 0 ? std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
    return (q - (a + t * ab)).norm();
}

// x = 0..n, y alternating 0 / amplitude: a zig-zag along X.
Path zigzag(int n, double amplitude) {
    Path p;
    p.start({0, 0, 0});
    for (int i = 1; i <= n; ++i)
        p.moveTo({double(i), (i % 2) ? amplitude : 0.0, 0});
    return p;
}

} // namespace

class TstToolpathLod : public QObject {
    Q_OBJECT
private slots:
    void emptyPath();
    void mismatchedInputIsRejected();
    void straightRunIsOneCell();
    void zigzagWithinToleranceCollapses();
    void zigzagBeyondToleranceIsKept();
    void runsSplitAtKindBreakAndLimit();
    void randomPathStaysWithinTolerance();
    void retracesAreKeptOnce();
    void toleranceRaisedOverBudget();
    void progressOnStraightRuns();
    void progressMonotonicAndExactAtEnds();
    void progressOverRetracedRun();
};

void TstToolpathLod::emptyPath() {
    const Path p;
    const ToolpathLod lod(p.view());
    QCOMPARE(lod.cellCount(), std::size_t(0));
    QCOMPARE(lod.runCount(), std::size_t(0));
    QCOMPARE(lod.toleranceMm(), 0.0);
    const LodProgress pr = lod.progress(p.view(), 0);
    QCOMPARE(pr.doneCells, std::size_t(0));
    QCOMPARE(pr.partialSegments, std::size_t(0));
}

void TstToolpathLod::mismatchedInputIsRejected() {
    Path p = zigzag(4, 0.0);
    p.ids.pop_back();
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, ToolpathLod(p.view()));
    const Path q = zigzag(4, 0.0);
    const ToolpathLod lod(q.view());
    QVERIFY_THROWS_EXCEPTION(std::out_of_range, lod.runOf(4));
}

void TstToolpathLod::straightRunIsOneCell() {
    const Path p = zigzag(10, 0.0);
    const ToolpathLod lod(p.view());
    // 1/1000 of the 10 mm diagonal.
    QCOMPARE(lod.toleranceMm(), 0.01);
    QCOMPARE(lod.cellCount(), std::size_t(1));
    QCOMPARE(lod.cellStart(0), PathPointId(0));
    QCOMPARE(lod.cellEnd(0), PathPointId(10));
    for (std::size_t s = 0; s < p.size(); ++s)
        QCOMPARE(lod.cellOf(s), std::size_t(0));
    // A diagonal the caller knows is used as given.
    PathView view = p.view();
    view.diagonalMm = 2000.0;
    QCOMPARE(ToolpathLod(view).toleranceMm(), 2.0);
}

void TstToolpathLod::zigzagWithinToleranceCollapses() {
    // 0.05 mm of zig-zag on a 100 mm path: under the 0.1 mm tolerance, one cell.
    const Path p = zigzag(100, 0.05);
    const ToolpathLod lod(p.view());
    QVERIFY(std::abs(lod.toleranceMm() - 0.1) < 1e-6);
    QCOMPARE(lod.cellCount(), std::size_t(1));
    QCOMPARE(lod.cellStart(0), PathPointId(0));
    QCOMPARE(lod.cellEnd(0), PathPointId(100));
}

void TstToolpathLod::zigzagBeyondToleranceIsKept() {
    // 1 mm of zig-zag: every vertex is 1 mm from the chord of its neighbours, so every segment stays.
    const Path p = zigzag(100, 1.0);
    const ToolpathLod lod(p.view());
    QCOMPARE(lod.cellCount(), std::size_t(100));
    for (std::size_t s = 0; s < p.size(); ++s) {
        QCOMPARE(lod.cellOf(s), s);
        QCOMPARE(lod.cellStart(s), PathPointId(s));
        QCOMPARE(lod.cellEnd(s), PathPointId(s + 1));
    }
}

void TstToolpathLod::runsSplitAtKindBreakAndLimit() {
    Path p;
    p.start({0, 0, 0});
    for (int i = 1; i <= 600; ++i) // 600 collinear drawing segments: runs of 256, 256, 88
        p.moveTo({double(i), 0, 0});
    for (int i = 1; i <= 10; ++i) // 10 collinear travel segments on the same line: a run of their own
        p.moveTo({600.0 + i, 0, 0}, SegmentKind::Travel);
    p.start({610, 0, 0}); // a break (as after Home): the same place, a new point
    for (int i = 1; i <= 10; ++i)
        p.moveTo({610.0 + i, 0, 0});
    const ToolpathLod lod(p.view());
    QCOMPARE(lod.cellCount(), std::size_t(5));
    const std::size_t firsts[5] = {0, 256, 512, 600, 610};
    for (std::size_t c = 0; c < 5; ++c)
        QCOMPARE(lod.firstSegmentOfRun(lod.runOfCell(c)), firsts[c]);
    QCOMPARE(lod.cellKind(3), SegmentKind::Travel);
    QCOMPARE(lod.cellKind(4), SegmentKind::Draw);
    for (std::size_t s = 0; s < p.size(); ++s) {
        const std::size_t want = std::size_t(std::upper_bound(firsts, firsts + 5, s) - firsts) - 1;
        QCOMPARE(lod.cellOf(s), want);
        QCOMPARE(lod.cellKind(lod.cellOf(s)), p.kinds[s]);
    }
    QCOMPARE(lod.endSegmentOfRun(lod.runOfCell(4)), p.size());
}

void TstToolpathLod::randomPathStaysWithinTolerance() {
    std::mt19937 rng(7);
    std::normal_distribution<double> step(0.0, 0.05);
    std::uniform_int_distribution<int> flip(0, 199);
    Path p;
    Eigen::Vector3d at(0, 0, 0), dir(1, 0, 0);
    p.start(at);
    SegmentKind kind = SegmentKind::Draw;
    for (int i = 0; i < 20000; ++i) {
        dir = (dir + Eigen::Vector3d(step(rng), step(rng), 0.1 * step(rng))).normalized();
        at += 0.2 * dir;
        if (flip(rng) == 0)
            kind = kind == SegmentKind::Draw ? SegmentKind::Travel : SegmentKind::Draw;
        p.moveTo(at, kind);
    }
    const ToolpathLod lod(p.view());
    qInfo("%zu segments -> %zu cells, tolerance %.4f mm", p.size(), lod.cellCount(), lod.toleranceMm());
    QVERIFY(lod.cellCount() < p.size() / 2);
    QCOMPARE(lod.cellCount(), lod.runCount()); // a random walk retraces nothing
    double worst = 0;
    for (std::size_t s = 0; s < p.size(); ++s) {
        const std::size_t c = lod.cellOf(s);
        QCOMPARE(lod.cellKind(c), p.kinds[s]);
        const Eigen::Vector3d a = p.point(lod.cellStart(c)), b = p.point(lod.cellEnd(c));
        worst = std::max(worst, distanceToSegment(p.point(p.ids[2 * s + 1]), a, b));
        // Cells join up: the first segment of a cell starts at its start, the last ends at its end.
        if (s == lod.firstSegmentOfRun(lod.runOfCell(c)))
            QCOMPARE(p.ids[2 * s], lod.cellStart(c));
        if (s + 1 == lod.endSegmentOfRun(lod.runOfCell(c)))
            QCOMPARE(p.ids[2 * s + 1], lod.cellEnd(c));
    }
    QVERIFY2(worst <= lod.toleranceMm() * (1 + 1e-9), qPrintable(QString::number(worst)));
    QVERIFY(worst > 0.3 * lod.toleranceMm()); // the tolerance is used, not ignored
}

void TstToolpathLod::retracesAreKeptOnce() {
    // A 10 mm square, two segments a side, drawn twice: 16 segments, 8 decimated, of which the second pass draws all.
    Path p;
    const Eigen::Vector3d corners[4] = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}};
    p.start(corners[0]);
    for (int pass = 0; pass < 2; ++pass)
        for (int k = 0; k < 4; ++k) {
            const Eigen::Vector3d &a = corners[k], &b = corners[(k + 1) % 4];
            p.moveTo(0.5 * (a + b));
            p.moveTo(b);
        }
    // Then a drawn line back and forth (the return the other way round is the same line), and travel over it
    // (another kind: not a retrace).
    p.start({0, 20, 0});
    p.moveTo({10, 20, 0});
    p.moveTo({0, 20, 0});
    p.moveTo({10, 20, 0}, SegmentKind::Travel);
    const ToolpathLod lod(p.view());
    QCOMPARE(lod.runCount(), std::size_t(8 + 3));
    QCOMPARE(lod.cellCount(), std::size_t(4 + 2));
    for (std::size_t s = 0; s < 8; ++s) {
        QCOMPARE(lod.cellOf(s), lod.cellOf(s + 8));
        QCOMPARE(lod.cellOf(s), s / 2);
        QCOMPARE(lod.firstSegmentOfRun(lod.runOfCell(lod.cellOf(s))), 8 + 2 * (s / 2)); // the second pass's run
    }
    QCOMPARE(lod.cellOf(16), std::size_t(4));
    QCOMPARE(lod.cellOf(17), std::size_t(4));
    QCOMPARE(lod.firstSegmentOfRun(lod.runOfCell(4)), std::size_t(17)); // the later of the two
    QCOMPARE(lod.cellOf(18), std::size_t(5));
    QCOMPARE(lod.cellKind(5), SegmentKind::Travel);
}

void TstToolpathLod::toleranceRaisedOverBudget() {
    // 100 cells at 0.1 mm; with a budget of 10 the tolerance goes ×4 to 0.4 (still 100: the zig-zag is 1 mm), then
    // to 1.6 mm, where the zig-zag collapses into one cell.
    const Path p = zigzag(100, 1.0);
    LodLimits limits;
    limits.budget = 10;
    const ToolpathLod lod(p.view(), limits);
    const double diagonal = std::sqrt(100.0 * 100.0 + 1.0);
    QVERIFY(std::abs(lod.toleranceMm() - 16e-3 * diagonal) < 1e-9);
    QCOMPARE(lod.cellCount(), std::size_t(1));
    // At most three raises: with a budget of 0 it stops at ×64.
    limits.budget = 0;
    QVERIFY(std::abs(ToolpathLod(p.view(), limits).toleranceMm() - 64e-3 * diagonal) < 1e-9);
}

void TstToolpathLod::progressOnStraightRuns() {
    Path p;
    p.start({0, 0, 0});
    for (int i = 1; i <= 600; ++i)
        p.moveTo({double(i), 0, 0});
    const ToolpathLod lod(p.view()); // cells at 0, 256, 512
    struct Want {
        std::size_t done, cells, partial;
        double end;
    };
    const Want wants[] = {{0, 0, 0, 0},
                          {1, 0, 1, 1.0 / 256},
                          {100, 0, 100, 100.0 / 256},
                          {255, 0, 255, 255.0 / 256},
                          {256, 1, 0, 0},
                          {300, 1, 44, 44.0 / 256},
                          {512, 2, 0, 0},
                          {599, 2, 87, 87.0 / 88},
                          {600, 3, 0, 0}};
    for (const Want& w : wants) {
        const LodProgress pr = lod.progress(p.view(), w.done);
        QCOMPARE(pr.doneCells, w.cells);
        QCOMPARE(pr.partialSegments, w.partial);
        if (w.partial > 0)
            QVERIFY2(std::abs(pr.overlayEnd - w.end) < 1e-12, qPrintable(QString::number(w.done)));
    }
    QCOMPARE(lod.progress(p.view(), 600).run, lod.runCount());
}

void TstToolpathLod::progressMonotonicAndExactAtEnds() {
    // A hatch of short zig-zag rows with travel between: many runs, some decimated.
    Path p;
    p.start({0, 0, 0});
    for (int row = 0; row < 40; ++row) {
        const double y = row * 0.5;
        for (int i = 1; i <= 60; ++i)
            p.moveTo({(row % 2 ? 60.0 - i : double(i)), y + ((i % 2) ? 0.01 : 0.0), 0});
        p.moveTo({(row % 2 ? 0.0 : 60.0), y + 0.5, 0}, SegmentKind::Travel);
    }
    const ToolpathLod lod(p.view());
    const std::size_t n = p.size();
    QVERIFY(lod.cellCount() < n / 10);
    const LodProgress first = lod.progress(p.view(), 0);
    QCOMPARE(first.doneCells, std::size_t(0));
    QCOMPARE(first.partialSegments, std::size_t(0));
    const LodProgress last = lod.progress(p.view(), n);
    QCOMPARE(last.doneCells, lod.cellCount());
    QCOMPARE(last.partialSegments, std::size_t(0));
    LodProgress prev = first;
    for (std::size_t d = 1; d <= n; ++d) {
        const LodProgress pr = lod.progress(p.view(), d);
        // Done never goes back: more cells done, or the same cell further along.
        QVERIFY2(pr.doneCells > prev.doneCells ||
                     (pr.doneCells == prev.doneCells && pr.partialSegments >= prev.partialSegments &&
                      pr.overlayEnd >= prev.overlayEnd - 1e-12),
                 qPrintable(QString::number(d)));
        // The cells wholly done are exactly those before the cell of the first segment not done.
        if (d < n) {
            QCOMPARE(pr.doneCells, lod.cellOf(d));
            QCOMPARE(pr.partialSegments, d - lod.firstSegmentOfRun(lod.runOfCell(lod.cellOf(d))));
        }
        prev = pr;
    }
}

void TstToolpathLod::progressOverRetracedRun() {
    // A line drawn twice (two runs, one cell: the second's): progress inside the first pass leaves the cell
    // pending with no overlay; inside the second pass the overlay covers the done part.
    Path p;
    p.start({0, 0, 0});
    for (int i = 1; i <= 10; ++i)
        p.moveTo({double(i), 0, 0});
    p.start({0, 0, 0});
    for (int i = 1; i <= 10; ++i)
        p.moveTo({double(i), 0, 0});
    const ToolpathLod lod(p.view());
    QCOMPARE(lod.runCount(), std::size_t(2));
    QCOMPARE(lod.cellCount(), std::size_t(1));
    for (std::size_t d = 0; d < 10; ++d) {
        const LodProgress pr = lod.progress(p.view(), d);
        QCOMPARE(pr.doneCells, std::size_t(0));
        QCOMPARE(pr.partialSegments, std::size_t(0));
    }
    const LodProgress second = lod.progress(p.view(), 13);
    QCOMPARE(second.doneCells, std::size_t(0));
    QCOMPARE(second.partialSegments, std::size_t(3));
    QVERIFY(std::abs(second.overlayEnd - 0.3) < 1e-12);
    QCOMPARE(lod.progress(p.view(), 20).doneCells, std::size_t(1));
}

QTEST_APPLESS_MAIN(TstToolpathLod)
#include "tst_toolpath_lod.moc"
