// Tests of the 3D scene under Xvfb: actor transforms equal the FK result, the toolpath's colours follow progress, a
// rendered frame shows the effector and path where they project.
#include "core/kinematics/kinematics.h"
#include "core/program/program.h"
#include "ui/view3d/view3d_panel.h"
#include "ui/view3d/vtk_widget.h"
#include "ui/view3d/workspace_scene.h"

#include <QtTest>

#include <random>

// LeakSanitizer: Mesa/VTK's GLX set-up (XGetVisualInfo, once per window) and D-Bus keep memory
// until exit; not ours.
extern "C" const char* __lsan_default_suppressions() {
    return "leak:XGetVisualInfo\nleak:libdbus-1.so\n";
}

using namespace delta;
using delta::ui::Rgb;
using delta::ui::VtkWidget;
using delta::ui::WorkspaceScene;
namespace colors = delta::ui::sceneColors;

class TstView3dScene : public QObject {
    Q_OBJECT
private slots:
    void actorsFollowForwardKinematics();
    void impossibleStateChangesNothing();
    void nonSymmetricProfile();
    void toolpathKindsAndProgress();
    void xyRegionAndWorkspaceLayers();
    void renderedFrameShowsEffectorAndPath();
    void levelOfDetailData();
    void levelOfDetailWhileInteracting();
    void panelUpdatesFromCounts();
};

namespace {
Eigen::Vector3d translation(const std::array<double, 16>& m) {
    return {m[3], m[7], m[11]};
}

void checkPose(const WorkspaceScene& scene, const RobotProfile& profile, const Eigen::Vector3d& effector,
               const Drops& drops) {
    QVERIFY((translation(scene.actorMatrix(WorkspaceScene::Part::Effector)) - effector).norm() < 1e-9);
    for (int c = 0; c < kColumnCount; ++c) {
        const ColumnProfile& col = profile.columns[std::size_t(c)];
        const Eigen::Vector3d joint(col.axisXMm, col.axisYMm, col.heightMm - drops[c]);
        QVERIFY((translation(scene.actorMatrix(WorkspaceScene::Part::Runner, c)) - joint).norm() < 1e-9);
        QVERIFY((translation(scene.actorMatrix(WorkspaceScene::Part::Column, c)) -
                 Eigen::Vector3d(col.axisXMm, col.axisYMm, 0.5 * col.heightMm))
                    .norm() < 1e-9);
        const Eigen::Vector3d effJoint = effector + Eigen::Vector3d(col.effectorOffsetXMm, col.effectorOffsetYMm, 0);
        const WorkspaceScene::LinkEnds a = scene.linkEnds(c, 0), b = scene.linkEnds(c, 1);
        // Each link runs from its runner joint to the effector joint (shifted along the pair), with the link's length.
        for (const auto& e : {a, b}) {
            QVERIFY(std::abs((e.top - e.bottom).norm() - col.linkMm) < 1e-9);
            QVERIFY(std::abs((e.top - joint).norm() - 0.5 * WorkspaceScene::kLinkPairSpacingMm) < 1e-9);
            QVERIFY(((e.top - joint) - (e.bottom - effJoint)).norm() < 1e-9);
        }
        // The pair is a parallelogram: parallel links, spacing as designed, shifted horizontally.
        QVERIFY(((a.top - a.bottom) - (b.top - b.bottom)).norm() < 1e-9);
        QVERIFY(std::abs((a.top - b.top).norm() - WorkspaceScene::kLinkPairSpacingMm) < 1e-9);
        QVERIFY(std::abs((a.top - b.top).z()) < 1e-12);
    }
}

bool near(QRgb c, const Rgb& want, int tol) {
    return std::abs(qRed(c) - want[0]) <= tol && std::abs(qGreen(c) - want[1]) <= tol &&
           std::abs(qBlue(c) - want[2]) <= tol;
}

double pointSegmentDistance3(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const Eigen::Vector3d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(1e-12, ab.squaredNorm()), 0.0, 1.0);
    return (a + t * ab - p).norm();
}

// A pen-plotter hatch on the bed (z = 1): `rows` rows along x from −120 to 120 at y = −150 + 10·row,
// each of `perRow` drawing moves zig-zagging ±0.05 mm in y (below the decimation tolerance, so a
// row decimates to a few segments), with pen up, a rapid move and pen down between rows.
Program hatch(int rows, int perRow, int passes = 1) {
    Program p;
    p.startMm = {-120, -150, 11};
    for (int r = 0; r < rows * passes; ++r) {
        const double y = -150 + 10.0 * (r % rows);
        p.steps.push_back(Step::move({-120, y, 11}, 50, true));
        p.steps.push_back(Step::pen(true, {-120, y, 1}, 10, false));
        for (int i = 1; i <= perRow; ++i)
            p.steps.push_back(Step::move({-120 + 240.0 * i / perRow, y + ((i & 1) ? 0.05 : -0.05), 1}, 20, false));
        p.steps.push_back(Step::pen(false, {120, y, 11}, 10, false));
    }
    return p;
}

double pointSegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const Eigen::Vector2d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(1e-12, ab.squaredNorm()), 0.0, 1.0);
    return (a + t * ab - p).norm();
}
} // namespace

void TstView3dScene::actorsFollowForwardKinematics() {
    VtkWidget w;
    const RobotProfile profile = RobotProfile::thesisPrototype();
    WorkspaceScene scene(w.renderer(), profile);
    const Kinematics kin(profile);
    std::mt19937 rng(8);
    std::uniform_real_distribution<double> ux(-60, 60), uz(60, 250);
    int checked = 0;
    for (int i = 0; i < 200 && checked < 50; ++i) {
        const Eigen::Vector3d p(ux(rng), ux(rng), uz(rng));
        if (!kin.check(p).ok())
            continue;
        const EncoderCounts counts = *kin.inverseCounts(p);
        QVERIFY(scene.setCounts(counts));
        const Eigen::Vector3d fk = *kin.forwardCounts(counts); // the counts are rounded: FK of them, not p
        QVERIFY((scene.effectorPosition() - fk).norm() < 1e-9);
        checkPose(scene, profile, fk, kin.countsToDrops(counts));
        ++checked;
    }
    QCOMPARE(checked, 50);
    // The thesis' set points for (0, 0, 100) put the effector there within a count's worth.
    QVERIFY(scene.setEffectorPosition({0, 0, 100}));
    checkPose(scene, profile, {0, 0, 100}, scene.drops());
}

void TstView3dScene::impossibleStateChangesNothing() {
    VtkWidget w;
    const RobotProfile profile = RobotProfile::thesisPrototype();
    WorkspaceScene scene(w.renderer(), profile);
    QVERIFY(scene.setEffectorPosition({10, -20, 150}));
    const auto before = scene.actorMatrix(WorkspaceScene::Part::Effector);
    QVERIFY(!scene.setDrops(Drops(0, 0, 400)));         // links cannot meet
    QVERIFY(!scene.setEffectorPosition({500, 0, 100})); // out of reach
    QCOMPARE(scene.actorMatrix(WorkspaceScene::Part::Effector), before);
    QVERIFY((scene.effectorPosition() - Eigen::Vector3d(10, -20, 150)).norm() < 1e-9);
}

void TstView3dScene::nonSymmetricProfile() {
    VtkWidget w;
    RobotProfile profile = RobotProfile::thesisPrototype();
    profile.columns[1].linkMm = 245;
    profile.columns[2].heightMm = 480;
    profile.columns[0].effectorOffsetXMm = 5;
    profile.columns[0].effectorOffsetYMm = 30;
    WorkspaceScene scene(w.renderer(), profile);
    const Kinematics kin(profile);
    const Drops drops(150, 140, 120);
    QVERIFY(scene.setDrops(drops));
    checkPose(scene, profile, *kin.forward(drops), drops);
}

void TstView3dScene::toolpathKindsAndProgress() {
    VtkWidget w;
    WorkspaceScene scene(w.renderer(), RobotProfile::thesisPrototype());
    Program p;
    p.startMm = {0, 0, 120};
    p.steps.push_back(Step::move({-40, -40, 110}, 50, true));       // 0 travel (G0)
    p.steps.push_back(Step::pen(true, {-40, -40, 100}, 10, false)); // 1 travel (pen down)
    p.steps.push_back(Step::move({40, -40, 100}, 20, false));       // 2 draw
    p.steps.push_back(Step::dwell(0.5));                            // 3 no segment
    p.steps.push_back(Step::move({40, 40, 100}, 20, false));        // 4 draw
    p.steps.push_back(Step::pen(false, {40, 40, 110}, 10, false));  // 5 travel (pen up)
    p.steps.push_back(Step::move({0, 0, 110}, 20, false));          // 6 travel: a feed move with the pen up
    scene.setProgram(p);
    QCOMPARE(scene.segmentCount(), std::size_t(6));
    using K = delta::ui::SegmentKind;
    const K kinds[] = {K::Travel, K::Travel, K::Draw, K::Draw, K::Travel, K::Travel};
    for (std::size_t s = 0; s < 6; ++s)
        QCOMPARE(scene.segmentKind(s), kinds[s]);
    QCOMPARE(scene.segmentColor(0), colors::travelPending);
    QCOMPARE(scene.segmentColor(2), colors::drawPending);
    QCOMPARE(scene.currentSegment(), std::optional<std::size_t>(0));

    scene.setProgress(3); // steps 0..2 done; step 3 is a dwell: nothing highlighted
    QCOMPARE(scene.segmentColor(0), colors::travelDone);
    QCOMPARE(scene.segmentColor(1), colors::travelDone);
    QCOMPARE(scene.segmentColor(2), colors::drawDone);
    QCOMPARE(scene.segmentColor(3), colors::drawPending);
    QVERIFY(!scene.currentSegment());
    scene.setProgress(4); // step 4 is being run: its segment (3) is highlighted
    QCOMPARE(scene.currentSegment(), std::optional<std::size_t>(3));
    scene.setProgress(1); // back (a new run): later segments pending again
    QCOMPARE(scene.segmentColor(0), colors::travelDone);
    QCOMPARE(scene.segmentColor(2), colors::drawPending);
    scene.setProgress(100); // clamped to the end: all done, nothing current
    QCOMPARE(scene.segmentColor(5), colors::travelDone);
    QVERIFY(!scene.currentSegment());

    // Without pen steps every feed move draws.
    Program q;
    q.steps.push_back(Step::move({10, 0, 100}, 20, false));
    q.steps.push_back(Step::move({20, 0, 100}, 20, true));
    scene.setProgram(q);
    QCOMPARE(scene.segmentKind(0), K::Draw);
    QCOMPARE(scene.segmentKind(1), K::Travel);
}

void TstView3dScene::xyRegionAndWorkspaceLayers() {
    VtkWidget w;
    const RobotProfile profile = RobotProfile::thesisPrototype();
    WorkspaceScene scene(w.renderer(), profile);
    QVERIFY(scene.setEffectorPosition({0, 0, 100}));
    scene.setXyRegionVisible(true);
    QCOMPARE(scene.xyRegionZMm(), 100.0);
    // The grid of reachable 5 mm cells covers core's slice area to within the cells along its edge.
    const double grid = double(scene.xyRegionCellCount()) * 25.0;
    const double area = scene.xyRegionAreaMm2();
    QVERIFY(area > 1000);
    QVERIFY(std::abs(grid - area) / area < 0.08);
    // Moving the effector up re-slices.
    QVERIFY(scene.setEffectorPosition({0, 0, 200}));
    QCOMPARE(scene.xyRegionZMm(), 200.0);

    scene.setWorkspaceVisible(true, 8.0);
    QVERIFY(scene.workspaceTriangleCount() > 100);
    QVERIFY(scene.workspaceVolumeMm3() > 1e5);
    // Condition colours: isotropic is green, singular red.
    QCOMPARE(WorkspaceScene::conditionColor(1.0), (Rgb{60, 170, 80}));
    QCOMPARE(WorkspaceScene::conditionColor(std::numeric_limits<double>::infinity()), (Rgb{210, 40, 40}));
}

void TstView3dScene::renderedFrameShowsEffectorAndPath() {
    VtkWidget w;
    const RobotProfile profile = RobotProfile::thesisPrototype();
    WorkspaceScene scene(w.renderer(), profile);
    w.resize(640, 480);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));

    // Iso view: the background in a corner.
    QImage img = w.grabFrame();
    QVERIFY(near(img.pixel(3, 3), colors::background, 3));

    // Top view, effector at (20, -10, 120), a job on the bed with its current segment along y = −150.
    QVERIFY(scene.setEffectorPosition({20, -10, 120}));
    Program p;
    p.startMm = {-120, -150, 1};
    p.steps.push_back(Step::move({120, -150, 1}, 20, false));
    p.steps.push_back(Step::move({120, -120, 1}, 20, false));
    p.steps.push_back(Step::move({-120, -120, 1}, 50, true)); // travel (G0) back along y = −120
    scene.setProgram(p);
    scene.setProgress(0);
    scene.setView(WorkspaceScene::View::Top);
    img = w.grabFrame();
    QCOMPARE(w.glErrorCount(), 0);

    // A point of the effector's top face clear of the links' images: effector red there.
    const Eigen::Vector3d e = scene.effectorPosition();
    std::optional<Eigen::Vector2d> best;
    double bestClear = 0;
    for (int k = 0; k < 36; ++k) {
        const double a = k * 10.0 * std::numbers::pi / 180.0;
        const Eigen::Vector3d q = e + Eigen::Vector3d(20 * std::cos(a), 20 * std::sin(a), 4.0);
        const auto px = scene.projectToPixel(q);
        QVERIFY(px);
        double clear = 1e9;
        for (int c = 0; c < 3; ++c)
            for (int l = 0; l < 2; ++l) {
                const auto ends = scene.linkEnds(c, l);
                clear = std::min(clear, pointSegmentDistance(*px, *scene.projectToPixel(ends.top),
                                                             *scene.projectToPixel(ends.bottom)));
            }
        if (clear > bestClear) {
            bestClear = clear;
            best = px;
        }
    }
    QVERIFY(best && bestClear > 6);
    const QRgb eff = img.pixel(int(std::lround(best->x())), int(std::lround(best->y())));
    qInfo("effector pixel at (%.0f, %.0f): %d %d %d", best->x(), best->y(), qRed(eff), qGreen(eff), qBlue(eff));
    QVERIFY(qRed(eff) > 120 && qRed(eff) > qGreen(eff) + 80 && qRed(eff) > qBlue(eff) + 80);

    // The current segment's middle is drawn in the highlight colour.
    const auto mid = scene.projectToPixel({0, -150, 1});
    QVERIFY(mid);
    bool found = false;
    for (int dy = -2; dy <= 2 && !found; ++dy)
        found =
            near(img.pixel(int(std::lround(mid->x())), int(std::lround(mid->y())) + dy), colors::currentSegment, 30);
    QVERIFY(found);
    // After the step is done, the segment is a done drawing move, the next one is current.
    auto drawnAs = [&](const QImage& image, const Eigen::Vector2d& at, const Rgb& want) {
        for (int dy = -2; dy <= 2; ++dy)
            if (near(image.pixel(int(std::lround(at.x())), int(std::lround(at.y())) + dy), want, 30))
                return true;
        return false;
    };
    const auto travelMid = scene.projectToPixel({0, -120, 1});
    QVERIFY(travelMid);
    QVERIFY(drawnAs(img, *travelMid, colors::travelPending));
    scene.setProgress(1);
    img = w.grabFrame();
    QVERIFY(drawnAs(img, *mid, colors::drawDone));
    QVERIFY(drawnAs(img, *travelMid, colors::travelPending));
    // All done: the travel move in its own done colour, the drawing one still in its.
    scene.setProgress(3);
    img = w.grabFrame();
    QVERIFY(drawnAs(img, *mid, colors::drawDone));
    QVERIFY(drawnAs(img, *travelMid, colors::travelDone));
    QVERIFY(!scene.currentSegment());
    QCOMPARE(w.glErrorCount(), 0);
    QCOMPARE(VtkWidget::vtkMessageCount(), 0);
}

void TstView3dScene::levelOfDetailData() {
    VtkWidget w;
    WorkspaceScene scene(w.renderer(), RobotProfile::thesisPrototype());
    const Program p = hatch(6, 300);
    scene.setProgram(p);
    const std::size_t n = scene.segmentCount();
    QCOMPARE(n, std::size_t(6 * 303));
    const std::size_t m = scene.buildLevelOfDetail();
    qInfo("%zu segments -> %zu decimated (tolerance %.3f mm, %.2f ms)", n, m, scene.levelOfDetailToleranceMm(),
          scene.levelOfDetailBuildMs());
    QVERIFY(scene.levelOfDetailUseful());
    QVERIFY(m > 6 && m < n / 20);
    const double tol = scene.levelOfDetailToleranceMm();
    QVERIFY(tol > 0.1 && tol < 0.5); // 1/1000 of the hatch's 244 mm diagonal

    // Every segment belongs to one decimated segment of its own kind, in order, with both its ends
    // within the tolerance of it; decimated segments start and end on original vertices.
    std::size_t prev = 0;
    for (std::size_t s = 0; s < n; ++s) {
        const std::size_t j = scene.lodSegmentOf(s);
        QVERIFY(j == prev || j == prev + 1);
        const auto [a, b] = scene.segmentEnds(s);
        const auto [la, lb] = scene.lodSegmentEnds(j);
        if (s == 0 || j != prev)
            QVERIFY((la - a).norm() < 1e-4); // starts where its first segment starts
        if (s + 1 == n || scene.lodSegmentOf(s + 1) != j)
            QVERIFY((lb - b).norm() < 1e-4); // ends where its last one ends
        QVERIFY(pointSegmentDistance3(a, la, lb) <= tol + 1e-4);
        QVERIFY(pointSegmentDistance3(b, la, lb) <= tol + 1e-4);
        prev = j;
    }
    QCOMPARE(prev + 1, m);
    // Kinds: no decimated segment mixes drawing and travel.
    for (std::size_t s = 1; s < n; ++s)
        if (scene.lodSegmentOf(s) == scene.lodSegmentOf(s - 1))
            QCOMPARE(scene.segmentKind(s), scene.segmentKind(s - 1));

    // Progress: the decimated path draws every segment in the colour the full path does, at
    // progress values at run boundaries, inside runs, at the start and at the end.
    std::vector<std::size_t> progress = {
        0, 1, 2, 3, 100, 258, 259, 260, 303, 304, 305, 306, 500, 907, 1111, p.steps.size() - 1, p.steps.size()};
    std::mt19937 rng(8);
    std::uniform_int_distribution<std::size_t> any(0, p.steps.size());
    for (int i = 0; i < 20; ++i)
        progress.push_back(any(rng));
    int mismatches = 0;
    for (const std::size_t done : progress) {
        scene.setProgress(done);
        for (std::size_t s = 0; s < n; ++s)
            if (scene.lodDrawnColor(s) != scene.segmentColor(s) && ++mismatches < 5)
                qWarning("progress %zu: segment %zu drawn %d %d %d in the decimated path", done, s,
                         scene.lodDrawnColor(s)[0], scene.lodDrawnColor(s)[1], scene.lodDrawnColor(s)[2]);
    }
    QCOMPARE(mismatches, 0);

    // The same hatch twice over (a two-pass job): the second pass draws over the first, so the
    // decimated path keeps only the second pass's drawing segments, and draws each first-pass
    // segment's place in the colour of the second-pass segment there (as the full path shows it).
    const Program twice = hatch(6, 300, 2);
    scene.setProgram(twice);
    const std::size_t pass = n, m2 = scene.buildLevelOfDetail();
    qInfo("two passes: %zu segments -> %zu decimated", 2 * n, m2);
    QVERIFY(m2 < m + 6);
    for (std::size_t s = 0; s < pass; ++s)
        if (scene.segmentKind(s) == delta::ui::SegmentKind::Draw)
            QCOMPARE(scene.lodSegmentOf(s), scene.lodSegmentOf(s + pass));
    mismatches = 0;
    for (const std::size_t done : {std::size_t(0), std::size_t(120), pass / 2, pass + 1, pass + 120, pass + 305,
                                   pass + 900, 2 * pass - 1, 2 * pass}) {
        scene.setProgress(done);
        for (std::size_t s = 0; s < 2 * pass; ++s) {
            if ((scene.segmentEnds(s).first - scene.segmentEnds(s).second).norm() < 1e-9)
                continue; // the job's first move goes nowhere: it draws nothing in either path
            const bool retraced = s < pass && scene.lodSegmentOf(s) == scene.lodSegmentOf(s + pass);
            const Rgb want = scene.segmentColor(retraced ? s + pass : s);
            if (scene.lodDrawnColor(s) != want && ++mismatches < 5)
                qWarning("two passes, progress %zu: segment %zu drawn %d %d %d", done, s, scene.lodDrawnColor(s)[0],
                         scene.lodDrawnColor(s)[1], scene.lodDrawnColor(s)[2]);
        }
    }
    QCOMPARE(mismatches, 0);

    // A new program drops the decimated path; one that does not decimate is not used.
    Program zig;
    zig.startMm = {0, 0, 100};
    for (int i = 1; i <= 50; ++i)
        zig.steps.push_back(Step::move({10.0 * i, (i & 1) ? 20.0 : 0.0, 100}, 20, false));
    scene.setProgram(zig);
    QCOMPARE(scene.buildLevelOfDetail(), std::size_t(50));
    QVERIFY(!scene.levelOfDetailUseful());
}

void TstView3dScene::levelOfDetailWhileInteracting() {
    using Drawn = WorkspaceScene::PathDrawn;
    VtkWidget w;
    WorkspaceScene scene(w.renderer(), RobotProfile::thesisPrototype());
    w.resize(640, 480);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    scene.setView(WorkspaceScene::View::Top);
    QVERIFY(scene.setEffectorPosition({20, 40, 150})); // clear of the rows at y −150 … −100
    const Program p = hatch(6, 300);
    scene.setProgram(p);
    w.grabFrame();
    QCOMPARE(scene.lastPathDrawn(), Drawn::Full);

    // Row 0's drawing moves are steps 2 … 301; step 120 is inside its first decimated run (the
    // first 256 moves): the run's done part needs the overlay, its pending part must stay pending.
    scene.setProgress(120);
    QCOMPARE(scene.currentSegment(), std::optional<std::size_t>(120));
    auto drawnAs = [&](const QImage& image, const Eigen::Vector3d& world, const Rgb& want) {
        const auto at = scene.projectToPixel(world);
        if (!at)
            return false;
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -2; dy <= 2; ++dy)
                if (near(image.pixel(int(std::lround(at->x())) + dx, int(std::lround(at->y())) + dy), want, 30))
                    return true;
        return false;
    };
    const Eigen::Vector3d doneInRun(-60, -150, 1), pendingInRun(40, -150, 1),
        pendingRow(0, -120, 1); // row 1 is under the top frame
    const Eigen::Vector3d current = 0.5 * (scene.segmentEnds(120).first + scene.segmentEnds(120).second);

    w.setInteracting(true);
    QCOMPARE(w.desiredUpdateRate(), VtkWidget::kInteractiveUpdateRate);
    const QImage moving = w.grabFrame();
    QCOMPARE(scene.lastPathDrawn(), Drawn::Decimated);
    QVERIFY(scene.levelOfDetailUseful());
    QVERIFY(drawnAs(moving, doneInRun, colors::drawDone));
    QVERIFY(drawnAs(moving, pendingInRun, colors::drawPending));
    QVERIFY(drawnAs(moving, pendingRow, colors::drawPending));
    QVERIFY(drawnAs(moving, current, colors::currentSegment));

    w.setInteracting(false);
    QCOMPARE(w.desiredUpdateRate(), VtkWidget::kStillUpdateRate);
    const QImage still = w.grabFrame();
    QCOMPARE(scene.lastPathDrawn(), Drawn::Full);
    QVERIFY(drawnAs(still, doneInRun, colors::drawDone));
    QVERIFY(drawnAs(still, pendingInRun, colors::drawPending));
    QVERIFY(drawnAs(still, pendingRow, colors::drawPending));
    QVERIFY(drawnAs(still, current, colors::currentSegment));

    // Later: row 0 done (a travel run in progress), the decimated frame agrees again.
    scene.setProgress(305);
    w.setInteracting(true);
    const QImage later = w.grabFrame();
    QCOMPARE(scene.lastPathDrawn(), Drawn::Decimated);
    QVERIFY(drawnAs(later, doneInRun, colors::drawDone));
    QVERIFY(drawnAs(later, pendingInRun, colors::drawDone));
    QVERIFY(drawnAs(later, pendingRow, colors::drawPending));

    // Level of detail off: the full path while moving too; toolpath hidden: none.
    scene.setLevelOfDetailEnabled(false);
    w.grabFrame();
    QCOMPARE(scene.lastPathDrawn(), Drawn::Full);
    scene.setLevelOfDetailEnabled(true);
    scene.setToolpathVisible(false);
    w.grabFrame();
    QCOMPARE(scene.lastPathDrawn(), Drawn::None);
    scene.setToolpathVisible(true);
    w.setInteracting(false);
    w.grabFrame();
    QCOMPARE(scene.lastPathDrawn(), Drawn::Full);
    QCOMPARE(w.glErrorCount(), 0);
    QCOMPARE(VtkWidget::vtkMessageCount(), 0);
}

void TstView3dScene::panelUpdatesFromCounts() {
    const RobotProfile profile = RobotProfile::thesisPrototype();
    delta::ui::View3dPanel panel(profile);
    panel.resize(640, 520);
    panel.show();
    // A top-level holding a native child window: wait for the view's first frame rather than
    // the top-level's expose flag.
    QTRY_VERIFY_WITH_TIMEOUT(panel.view()->frameCount() > 0, 20000);
    const Kinematics kin(profile);
    const EncoderCounts counts = *kin.inverseCounts({30, 20, 90});
    panel.setCounts({counts[0], counts[1], counts[2]});
    QVERIFY((panel.scene().effectorPosition() - *kin.forwardCounts(counts)).norm() < 1e-9);
    const int frames = panel.view()->frameCount();
    QTRY_VERIFY_WITH_TIMEOUT(panel.view()->frameCount() > frames, 20000); // a coalesced redraw followed
    panel.viewFront();
    panel.setWorkspaceVisible(true);
    QVERIFY(panel.scene().workspaceVisible());
    QTRY_VERIFY_WITH_TIMEOUT(panel.view()->frameCount() > frames + 1, 20000);
    QCOMPARE(panel.view()->glErrorCount(), 0);
}

QTEST_MAIN(TstView3dScene)
#include "tst_view3d_scene_gl.moc"
