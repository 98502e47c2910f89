// Tests of the workspace: volume against Monte Carlo and under refinement, the boundary mesh, and XY slices against
// grid estimates.
#include "core/kinematics/kinematics.h"
#include "core/kinematics/workspace.h"

#include <Eigen/Geometry>
#include <QtTest>

#include <cmath>
#include <map>
#include <random>

using namespace delta;

namespace {

constexpr double kDeg = 3.141592653589793 / 180.0;

// Columns close to the centre and a minimum tilt on A: the slice has a hole around A's axis.
RobotProfile compactProfileWithHole() {
    RobotProfile p = RobotProfile::thesisPrototype();
    for (int i = 0; i < kColumnCount; ++i) {
        const double a = (90.0 + 120.0 * i) * kDeg;
        p.columns[size_t(i)].axisXMm = 100 * std::cos(a);
        p.columns[size_t(i)].axisYMm = 100 * std::sin(a);
        p.columns[size_t(i)].heightMm = 520;
    }
    p.columns[0].minTiltRad = 10 * kDeg;
    return p;
}

// Fraction of n uniform samples of the box [lo, hi] that checkPose accepts.
double monteCarloFraction(const Kinematics& k, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int n,
                          unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    int hits = 0;
    for (int s = 0; s < n; ++s) {
        const Eigen::Vector3d p = lo + (hi - lo).cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
        hits += portable::checkPose(k.geometry(), p.x(), p.y(), p.z()).reach == Reach::Ok;
    }
    return double(hits) / n;
}

} // namespace

class TstWorkspace : public QObject {
    Q_OBJECT
private slots:
    void volumeMatchesMonteCarlo();
    void volumeConverges();
    void reachableZMatchesCheckPose();
    void boundaryMeshIsClosed();
    void sliceAreaMatchesGrid_data();
    void sliceAreaMatchesGrid();
    void sliceWithHole();
    void sliceOutsideIsEmpty();
    void sliceVerticesLieOnTheBoundary();
};

void TstWorkspace::volumeMatchesMonteCarlo() {
    const RobotProfile p = RobotProfile::thesisPrototype();
    const Kinematics k(p);
    const Workspace ws = computeWorkspace(p, 2.0);
    QVERIFY(ws.volumeMm3 > 1e6);
    const Eigen::Vector3d lo = ws.boundsMin - Eigen::Vector3d::Constant(3),
                          hi = ws.boundsMax + Eigen::Vector3d::Constant(3);
    const double boxVolume = (hi - lo).prod();
    const int n = 400000;
    const double f = monteCarloFraction(k, lo, hi, n, 11);
    const double mc = f * boxVolume;
    const double sigma = std::sqrt(f * (1 - f) / n) * boxVolume;
    QVERIFY2(std::abs(mc - ws.volumeMm3) < 4 * sigma + 0.002 * ws.volumeMm3,
             qPrintable(QString("grid %1 mm³, Monte Carlo %2 ± %3 mm³").arg(ws.volumeMm3).arg(mc).arg(sigma)));
}

void TstWorkspace::volumeConverges() {
    const RobotProfile p = RobotProfile::thesisPrototype();
    const double v4 = computeWorkspace(p, 4.0, WorkspaceParts::VolumeOnly).volumeMm3;
    const double v2 = computeWorkspace(p, 2.0, WorkspaceParts::VolumeOnly).volumeMm3;
    const double v1 = computeWorkspace(p, 1.0, WorkspaceParts::VolumeOnly).volumeMm3;
    QVERIFY2(std::abs(v1 - v2) < 0.002 * v1, qPrintable(QString("%1 %2 %3").arg(v4).arg(v2).arg(v1)));
    QVERIFY2(std::abs(v2 - v4) < 0.01 * v1, qPrintable(QString("%1 %2 %3").arg(v4).arg(v2).arg(v1)));
    // The voxel count approximates the same set, coarser in z.
    const Workspace w1 = computeWorkspace(p, 2.0, WorkspaceParts::Voxels);
    QVERIFY(w1.boundary.triangles.empty());
    QVERIFY2(std::abs(w1.voxelVolumeMm3 - w1.volumeMm3) < 0.01 * w1.volumeMm3,
             qPrintable(QString("%1 vs %2").arg(w1.voxelVolumeMm3).arg(w1.volumeMm3)));
}

void TstWorkspace::reachableZMatchesCheckPose() {
    const RobotProfile p = RobotProfile::thesisPrototype();
    const Kinematics k(p);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> xy(-150, 150);
    int intervals = 0;
    for (int n = 0; n < 2000; ++n) {
        const double x = xy(rng), y = xy(rng);
        const auto zi = reachableZ(p, x, y);
        if (!zi) {
            for (double z = -5; z < 530; z += 5)
                QVERIFY(!k.check({x, y, z}).ok());
            continue;
        }
        ++intervals;
        QVERIFY(k.check({x, y, zi->lowMm}).ok());
        QVERIFY(k.check({x, y, zi->highMm}).ok());
        QVERIFY(k.check({x, y, 0.5 * (zi->lowMm + zi->highMm)}).ok());
        QVERIFY(!k.check({x, y, zi->lowMm - 1e-6}).ok());
        QVERIFY(!k.check({x, y, zi->highMm + 1e-6}).ok());
    }
    QVERIFY(intervals > 200);
}

void TstWorkspace::boundaryMeshIsClosed() {
    const Workspace ws = computeWorkspace(RobotProfile::thesisPrototype(), 4.0);
    const TriangleMesh& m = ws.boundary;
    QVERIFY(!m.triangles.empty());
    // Every edge is used as often in one direction as in the other (closed, consistently wound;
    // voxels touching along an edge give edges of four faces).
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
    for (const auto& t : m.triangles)
        for (int e = 0; e < 3; ++e)
            ++edges[{t[size_t(e)], t[size_t((e + 1) % 3)]}];
    for (const auto& [e, count] : edges) {
        const auto back = edges.find({e.second, e.first});
        QVERIFY(back != edges.end());
        QCOMPARE(back->second, count);
    }
    // Divergence theorem: the enclosed volume equals the voxel volume when the faces point outwards.
    double six = 0;
    for (const auto& t : m.triangles)
        six += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]]));
    QVERIFY2(std::abs(six / 6 - ws.voxelVolumeMm3) < 1e-6 * ws.voxelVolumeMm3,
             qPrintable(QString("%1 vs %2").arg(six / 6).arg(ws.voxelVolumeMm3)));
}

void TstWorkspace::sliceAreaMatchesGrid_data() {
    QTest::addColumn<double>("z");
    QTest::newRow("z 0") << 0.0;
    QTest::newRow("z 100") << 100.0;
    QTest::newRow("z 250") << 250.0;
    QTest::newRow("z 335") << 335.0;
}

void TstWorkspace::sliceAreaMatchesGrid() {
    QFETCH(double, z);
    const RobotProfile p = RobotProfile::thesisPrototype();
    const XYRegion r = workspaceSlice(p, z, 1.0);
    QVERIFY(!r.empty());
    QVERIFY(r.areaMm2 > 0);
    QVERIFY2(std::abs(r.areaMm2 - r.gridAreaMm2) < 0.01 * r.areaMm2 + 20,
             qPrintable(QString("polygon %1, grid %2").arg(r.areaMm2).arg(r.gridAreaMm2)));
    // Against a fine independent Monte Carlo estimate in the slice's bounding box.
    const Kinematics k(p);
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<double> ux(r.boundsMin.x() - 1, r.boundsMax.x() + 1),
        uy(r.boundsMin.y() - 1, r.boundsMax.y() + 1);
    const int n = 100000;
    int hits = 0;
    for (int s = 0; s < n; ++s)
        hits += portable::checkPose(k.geometry(), ux(rng), uy(rng), z).reach == Reach::Ok;
    const double box = (r.boundsMax.x() - r.boundsMin.x() + 2) * (r.boundsMax.y() - r.boundsMin.y() + 2);
    const double f = double(hits) / n, mc = f * box, sigma = std::sqrt(f * (1 - f) / n) * box;
    QVERIFY2(std::abs(mc - r.areaMm2) < 4 * sigma + 0.002 * r.areaMm2,
             qPrintable(QString("polygon %1, Monte Carlo %2 ± %3").arg(r.areaMm2).arg(mc).arg(sigma)));
}

void TstWorkspace::sliceWithHole() {
    const RobotProfile p = compactProfileWithHole();
    QVERIFY2(validate(p).empty(), formatErrors(validate(p)).c_str());
    const XYRegion r = workspaceSlice(p, 100, 1.0);
    int outer = 0, holes = 0;
    double holeArea = 0;
    for (const Polygon& poly : r.polygons) {
        if (poly.signedAreaMm2() > 0)
            ++outer;
        else {
            ++holes;
            holeArea += poly.signedAreaMm2();
        }
    }
    QCOMPARE(outer, 1);
    QCOMPARE(holes, 1);
    // The hole is the disc where A's link is steeper than 10°: radius 230 sin 10°.
    const double rHole = 230 * std::sin(10 * kDeg);
    QVERIFY2(std::abs(-holeArea - 3.141592653589793 * rHole * rHole) < 0.01 * 3.141592653589793 * rHole * rHole,
             qPrintable(QString::number(holeArea)));
    QVERIFY(std::abs(r.areaMm2 - r.gridAreaMm2) < 0.01 * r.areaMm2);
}

void TstWorkspace::sliceOutsideIsEmpty() {
    const RobotProfile p = RobotProfile::thesisPrototype();
    QVERIFY(workspaceSlice(p, -1, 2.0).empty());
    QVERIFY(workspaceSlice(p, 600, 2.0).empty());
    QCOMPARE(workspaceSlice(p, 600, 2.0).areaMm2, 0.0);
}

void TstWorkspace::sliceVerticesLieOnTheBoundary() {
    const RobotProfile p = RobotProfile::thesisPrototype();
    const Kinematics k(p);
    const XYRegion r = workspaceSlice(p, 100, 2.0);
    QVERIFY(r.vertexCount() > 50);
    for (const Polygon& poly : r.polygons)
        for (const Eigen::Vector2d& v : poly.vertices) {
            // Within 1e-6 mm of a point that is reachable and of one that is not.
            bool in = false, out = false;
            for (int a = 0; a < 16; ++a) {
                const double ang = a * 3.141592653589793 / 8;
                const Eigen::Vector2d q = v + 1e-6 * Eigen::Vector2d(std::cos(ang), std::sin(ang));
                (k.check({q.x(), q.y(), 100}).ok() ? in : out) = true;
            }
            QVERIFY(in && out);
        }
}

QTEST_APPLESS_MAIN(TstWorkspace)
#include "tst_workspace.moc"
