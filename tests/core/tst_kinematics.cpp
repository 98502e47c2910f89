// Tests of the host kinematics: thesis set points in counts, FK(IK) round trips on three profiles, every refusal
// reason, float vs double, Jacobian against finite differences, the exact segment check and the wrist IK.
#include "core/kinematics/kinematics.h"

#include <QtTest>

#include <cmath>
#include <random>

using namespace delta;

namespace {

constexpr double kDeg = 3.141592653589793 / 180.0;

RobotProfile symmetricProfile() {
    RobotProfile p = RobotProfile::thesisPrototype();
    p.name = "symmetric";
    for (int i = 0; i < kColumnCount; ++i) {
        const double a = (90.0 + 120.0 * i) * kDeg; // A on +Y, then B and C 120° apart
        p.columns[size_t(i)].axisXMm = 160 * std::cos(a);
        p.columns[size_t(i)].axisYMm = 160 * std::sin(a);
        p.columns[size_t(i)].heightMm = 520;
    }
    return p;
}

// Unequal links, heights and effector joint offsets on a non-equilateral layout.
RobotProfile asymmetricProfile() {
    RobotProfile p = RobotProfile::thesisPrototype();
    p.name = "asymmetric";
    const double axes[3][2] = {{8, 162}, {140, -70}, {-125, -95}};
    const double links[3] = {230, 245, 215};
    const double heights[3] = {520, 535, 505};
    const double offsets[3][2] = {{0, 22}, {19, -11}, {-20, -12}};
    for (int i = 0; i < kColumnCount; ++i) {
        ColumnProfile& c = p.columns[size_t(i)];
        c.axisXMm = axes[i][0];
        c.axisYMm = axes[i][1];
        c.linkMm = links[i];
        c.heightMm = heights[i];
        c.effectorOffsetXMm = offsets[i][0];
        c.effectorOffsetYMm = offsets[i][1];
    }
    return p;
}

RobotProfile profileByIndex(int i) {
    switch (i) {
    case 0:
        return RobotProfile::thesisPrototype();
    case 1:
        return symmetricProfile();
    default:
        return asymmetricProfile();
    }
}

// Uniform random reachable poses (rejection sampling in the bounding box of the columns).
std::vector<Eigen::Vector3d> reachablePoses(const Kinematics& k, int count, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> xy(-200, 200), z(0, 500);
    std::vector<Eigen::Vector3d> out;
    out.reserve(size_t(count));
    while (int(out.size()) < count) {
        const Eigen::Vector3d p(xy(rng), xy(rng), z(rng));
        if (portable::checkPose(k.geometry(), p.x(), p.y(), p.z()).reach == Reach::Ok)
            out.push_back(p);
    }
    return out;
}

} // namespace

class TstKinematics : public QObject {
    Q_OBJECT
private slots:
    void thesisCounts();
    void forwardFromThesisCounts();
    void roundTrip_data();
    void roundTrip();
    void floatMatchesDouble();
    void reasons_data();
    void reasons();
    void reachMessages();
    void jacobianMatchesFiniteDifferences();
    void conditionNumber();
    void segmentInside();
    void segmentWithUnreachableMiddle();
    void segmentLeavingThroughTravel();
    void segmentStartingOutside();
    void segmentMatchesDenseSampling();
    void wristInverse();
};

void TstKinematics::thesisCounts() {
    const Kinematics k(RobotProfile::thesisPrototype());
    const auto counts = k.inverseCounts({0, 0, 100});
    QVERIFY(counts.has_value());
    // Thesis §7.1 set points: eq. 5.8–5.10 × ER, rounded (see tst_portable_kinematics for the derivation).
    const double er = 10000.0 / 163.0;
    QCOMPARE((*counts)[0], std::int32_t(std::lround((420.0 - std::sqrt(230.0 * 230 - 150.0 * 150)) * er)));
    QCOMPARE((*counts)[1], std::int32_t(std::lround((420.0 - std::sqrt(230.0 * 230 - 135.0 * 135 - 80.0 * 80)) * er)));
    QCOMPARE((*counts)[2], std::int32_t(std::lround((410.0 - std::sqrt(230.0 * 230 - 130.0 * 130 - 86.0 * 86)) * er)));
    QCOMPARE((*counts)[0], 15070);
    QCOMPARE((*counts)[1], 15451);
    QCOMPARE((*counts)[2], 14777);
}

void TstKinematics::forwardFromThesisCounts() {
    const Kinematics k(RobotProfile::thesisPrototype());
    const auto p = k.forwardCounts({15070, 15451, 14777});
    QVERIFY(p.has_value());
    // One count is 16.3 µm of runner travel: the position is back within a few hundredths of a mm.
    QVERIFY2((*p - Eigen::Vector3d(0, 0, 100)).norm() < 0.05,
             qPrintable(QString::number((*p - Eigen::Vector3d(0, 0, 100)).norm())));
}

void TstKinematics::roundTrip_data() {
    QTest::addColumn<int>("profile");
    QTest::newRow("prototype") << 0;
    QTest::newRow("symmetric") << 1;
    QTest::newRow("asymmetric") << 2;
}

void TstKinematics::roundTrip() {
    QFETCH(int, profile);
    const RobotProfile prof = profileByIndex(profile);
    QVERIFY2(validate(prof).empty(), formatErrors(validate(prof)).c_str());
    const Kinematics k(prof);
    const auto poses = reachablePoses(k, 100000, 20261214u + unsigned(profile));
    double worst = 0;
    for (const Eigen::Vector3d& p : poses) {
        const auto d = k.inverse(p);
        QVERIFY(d.has_value());
        const auto q = k.forward(*d);
        QVERIFY(q.has_value());
        worst = std::max(worst, (*q - p).cwiseAbs().maxCoeff());
    }
    QVERIFY2(worst < 1e-9, qPrintable(QString("worst FK(IK(p)) error %1 mm").arg(worst)));
}

void TstKinematics::floatMatchesDouble() {
    for (int i = 0; i < 3; ++i) {
        const RobotProfile prof = profileByIndex(i);
        const Kinematics k(prof);
        const auto gf = prof.geometry<float>();
        const portable::ForwardSolver<float> fkf(gf);
        double worstIk = 0, worstFk = 0;
        for (const Eigen::Vector3d& p : reachablePoses(k, 20000, 7u + unsigned(i))) {
            float df[3];
            QVERIFY(portable::inverse(gf, float(p.x()), float(p.y()), float(p.z()), df));
            const Drops dd = *k.inverse(p);
            for (int c = 0; c < 3; ++c)
                worstIk = std::max(worstIk, std::abs(double(df[c]) - dd[c]));
            const float dIn[3] = {float(dd[0]), float(dd[1]), float(dd[2])};
            float x, y, z;
            QVERIFY(fkf.solve(dIn, x, y, z));
            worstFk = std::max(worstFk, (Eigen::Vector3d(x, y, z) - p).cwiseAbs().maxCoeff());
        }
        QVERIFY2(worstIk < 1e-3, qPrintable(QString("%1: IK float error %2 mm").arg(prof.name.c_str()).arg(worstIk)));
        QVERIFY2(worstFk < 1e-3, qPrintable(QString("%1: FK float error %2 mm").arg(prof.name.c_str()).arg(worstFk)));
    }
}

void TstKinematics::reasons_data() {
    QTest::addColumn<int>("change");
    QTest::addColumn<double>("x");
    QTest::addColumn<double>("y");
    QTest::addColumn<double>("z");
    QTest::addColumn<int>("reach");
    QTest::addColumn<int>("column");
    // change: 0 prototype, 1 minimum tilt 45° on column A.
    QTest::newRow("ok") << 0 << 0.0 << 0.0 << 100.0 << int(Reach::Ok) << -1;
    QTest::newRow("link cannot reach") << 0 << 0.0 << -250.0 << 100.0 << int(Reach::LinkCannotReach) << 0;
    QTest::newRow("runner above travel") << 0 << 0.0 << 0.0 << 400.0 << int(Reach::RunnerAboveTravel) << 0;
    QTest::newRow("runner below travel") << 2 << 0.0 << 0.0 << 10.0 << int(Reach::RunnerBelowTravel) << 1;
    QTest::newRow("link too steep") << 1 << 0.0 << 100.0 << 100.0 << int(Reach::LinkTooSteep) << 0;
    QTest::newRow("link too flat") << 0 << 0.0 << -74.0 << 100.0 << int(Reach::LinkTooFlat) << 0;
    QTest::newRow("singularity margin") << 0 << 0.0 << -78.0 << 100.0 << int(Reach::SingularityMargin) << 0;
    QTest::newRow("below bed") << 0 << 0.0 << 0.0 << -1.0 << int(Reach::BelowBed) << -1;
}

void TstKinematics::reasons() {
    QFETCH(int, change);
    QFETCH(double, x);
    QFETCH(double, y);
    QFETCH(double, z);
    QFETCH(int, reach);
    QFETCH(int, column);
    RobotProfile p = RobotProfile::thesisPrototype();
    if (change == 1)
        p.columns[0].minTiltRad = 45 * kDeg;
    if (change == 2)
        p.columns[1].maxDropMm = 300;
    const ReachCheck r = Kinematics(p).check({x, y, z});
    QCOMPARE(int(r.reach), reach);
    QCOMPARE(r.column, column);
    QCOMPARE(r.ok(), reach == int(Reach::Ok));
    QCOMPARE(r.message.empty(), reach == int(Reach::Ok));
}

void TstKinematics::reachMessages() {
    const Kinematics k(RobotProfile::thesisPrototype());
    QCOMPARE(QString::fromStdString(k.check({0, -250, 100}).message),
             QString("column A: the link (230 mm) cannot reach: the effector joint is 400 mm from the column axis"));
    QCOMPARE(
        QString::fromStdString(k.check({0, 0, 400}).message),
        QString(
            "column A: the runner would have to go 54.4 mm above its top limit (drop -54.4 mm, travel 0 to 420 mm)"));
    QCOMPARE(QString::fromStdString(k.check({0, 0, -1}).message), QString("Z -1 mm is below the bed (lowest Z 0 mm)"));
    QCOMPARE(QString::fromStdString(k.check({0, -74, 100}).message),
             QString("column A: the link would tilt 76.9° from vertical, flatter than its joint allows (75°)"));
    QCOMPARE(
        QString::fromStdString(k.check({0, -78, 100}).message),
        QString(
            "column A: the link would tilt 82.4° from vertical, within the singularity margin (10° from horizontal)"));
}

void TstKinematics::jacobianMatchesFiniteDifferences() {
    const Kinematics k(asymmetricProfile());
    for (const Eigen::Vector3d& p : reachablePoses(k, 200, 99u)) {
        const auto j = k.jacobian(p);
        QVERIFY(j.has_value());
        const double h = 1e-5;
        for (int a = 0; a < 3; ++a) {
            const Eigen::Vector3d e = Eigen::Vector3d::Unit(a) * h;
            const Drops numeric = (*k.inverse(p + e) - *k.inverse(p - e)) / (2 * h);
            QVERIFY2((j->col(a) - numeric).norm() < 1e-6, qPrintable(QString::number((j->col(a) - numeric).norm())));
        }
        // Drop rates = J · velocity: moving along v for dt changes the drops by J v dt.
        const Eigen::Vector3d v(3, -2, 1);
        const Drops predicted = *j * v * 1e-6;
        const Drops actual = *k.inverse(p + v * 1e-6) - *k.inverse(p);
        QVERIFY((predicted - actual).norm() < 1e-9);
    }
}

void TstKinematics::conditionNumber() {
    const Kinematics k(symmetricProfile());
    const double centre = k.conditionNumber({0, 0, 100});
    QVERIFY(centre >= 1.0);
    // Towards a column's link going horizontal the Jacobian degenerates.
    const double nearSingular = k.conditionNumber({0, 160 - 229.9, 100});
    QVERIFY2(nearSingular > 10 * centre, qPrintable(QString("%1 vs %2").arg(nearSingular).arg(centre)));
    QVERIFY(std::isinf(k.conditionNumber({0, -300, 100})));
    // The symmetric robot at its centre: J = [d_i/s | -1] with the d_i 120° apart, so JᵀJ is
    // diag(1.5 r²/s², 1.5 r²/s², 3): the condition number is sqrt(3 / (1.5 r²/s²)) = sqrt(2) s / r.
    const double r = 160, s = std::sqrt(230.0 * 230 - r * r);
    QVERIFY(std::abs(centre - std::max(std::sqrt(2.0) * s / r, r / (std::sqrt(2.0) * s))) < 1e-9);
}

void TstKinematics::segmentInside() {
    const SegmentCheck s = checkSegment(RobotProfile::thesisPrototype(), {-30, -30, 50}, {40, 30, 150});
    QVERIFY2(s.ok, s.message.c_str());
    QVERIFY(s.message.empty());
}

void TstKinematics::segmentWithUnreachableMiddle() {
    // Both ends are reachable; high up, the line between them passes close to column A, where its
    // runner would have to rise above the top platform (the set drop ≥ 0 is not convex).
    const RobotProfile p = RobotProfile::thesisPrototype();
    const Kinematics k(p);
    const Eigen::Vector3d a(50, 26, 329), b(-44, 29, 329);
    QVERIFY2(k.check(a).ok(), k.check(a).message.c_str());
    QVERIFY2(k.check(b).ok(), k.check(b).message.c_str());
    const Eigen::Vector3d mid = 0.5 * (a + b);
    QVERIFY(!k.check(mid).ok());
    const SegmentCheck s = k.checkSegment(a, b);
    QVERIFY(!s.ok);
    QVERIFY(s.t > 0 && s.t < 0.5);
    QCOMPARE(int(s.reach), int(Reach::RunnerAboveTravel));
    QCOMPARE(s.column, 0);
    // The reported point is the boundary: reachable just before it, refused just after.
    QVERIFY(k.check(a + (s.t - 1e-9) * (b - a)).ok());
    QVERIFY(!k.check(a + (s.t + 1e-9) * (b - a)).ok());
    QVERIFY((s.point - (a + s.t * (b - a))).norm() < 1e-9);
    QVERIFY(QString::fromStdString(s.message).startsWith("the segment leaves the workspace at "));
}

void TstKinematics::segmentLeavingThroughTravel() {
    const Kinematics k(RobotProfile::thesisPrototype());
    const Eigen::Vector3d a(0, 0, 100), b(0, 0, 450);
    const SegmentCheck s = k.checkSegment(a, b);
    QVERIFY(!s.ok);
    QCOMPARE(int(s.reach), int(Reach::RunnerAboveTravel));
    // Column C's runner reaches its top (drop 0) first, at z = 510 − sqrt(230² − 130² − 86²).
    const double zTop = 510 - std::sqrt(230.0 * 230 - 130.0 * 130 - 86.0 * 86);
    QVERIFY2(std::abs(s.point.z() - zTop) < 1e-9, qPrintable(QString::number(s.point.z())));
    QCOMPARE(s.column, 2);
}

void TstKinematics::segmentStartingOutside() {
    const Kinematics k(RobotProfile::thesisPrototype());
    const SegmentCheck s = k.checkSegment({0, 0, -5}, {0, 0, 100});
    QVERIFY(!s.ok);
    QCOMPARE(s.t, 0.0);
    QCOMPARE(int(s.reach), int(Reach::BelowBed));
    QVERIFY(QString::fromStdString(s.message).startsWith(
        "the segment starts outside the workspace at (0, 0, -5): Z -5 mm"));
}

void TstKinematics::segmentMatchesDenseSampling() {
    // Random segments: the exact check agrees with 5001 samples on whether the segment is clean,
    // and where it is not, no sample before its boundary is refused.
    const RobotProfile prof = asymmetricProfile();
    const Kinematics k(prof);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> xy(-120, 120), z(-10, 360), step(-80, 80);
    int clean = 0, dirty = 0;
    for (int n = 0; n < 300; ++n) {
        const Eigen::Vector3d a(xy(rng), xy(rng), z(rng));
        const Eigen::Vector3d b = a + Eigen::Vector3d(step(rng), step(rng), step(rng));
        const SegmentCheck s = k.checkSegment(a, b);
        double firstBad = 2;
        const int samples = 5000;
        for (int i = 0; i <= samples; ++i) {
            const double t = double(i) / samples;
            if (!k.check(a + t * (b - a)).ok()) {
                firstBad = t;
                break;
            }
        }
        if (s.ok) {
            ++clean;
            QVERIFY2(firstBad > 1,
                     qPrintable(QString("segment %1 reported clean, sample %2 refused").arg(n).arg(firstBad)));
        } else {
            ++dirty;
            QVERIFY2(
                firstBad >= s.t - 1e-12 && firstBad <= s.t + 1.0 / samples + 1e-12,
                qPrintable(QString("segment %1: boundary %2, first refused sample %3").arg(n).arg(s.t).arg(firstBad)));
        }
    }
    QVERIFY2(clean > 20 && dirty > 20, qPrintable(QString("%1 clean, %2 not").arg(clean).arg(dirty)));
}

void TstKinematics::wristInverse() {
    RobotProfile p = RobotProfile::thesisPrototype();
    QCOMPARE(int(Kinematics(p).wristInverse({10, 10, 10}).reach), int(WristReach::NoWrist));
    p.wrist = WristProfile{}; // a1 40, a2 30, θ4 within ±90°
    const Kinematics k(p);
    // Forward model of the DH table (Fig. 5.7): the tool is a1 + a2 cos θ4 out along the yaw
    // direction (from +Y towards +X by θ3) and a2 sin θ4 up.
    auto tool = [&](double t3, double t4) {
        const double r = 40 + 30 * std::cos(t4);
        return Eigen::Vector3d(r * std::sin(t3), r * std::cos(t3), 30 * std::sin(t4));
    };
    const Eigen::Vector3d target = tool(0.7, 0.4);
    const WristSolution s = k.wristInverse(target);
    QCOMPARE(int(s.reach), int(WristReach::Ok));
    QVERIFY(s.branches[0] && s.branches[1]);
    QVERIFY(std::abs(s.branches[0]->theta3Rad - 0.7) < 1e-12);
    QVERIFY(std::abs(s.branches[0]->theta4Rad - 0.4) < 1e-12);
    QVERIFY(std::abs(s.branches[1]->theta4Rad + 0.4) < 1e-12);
    QCOMPARE(int(k.wristInverse({0, 100, 0}).reach), int(WristReach::OutOfReach));
    QCOMPARE(QString::fromStdString(k.wristInverse({0, 100, 0}).message),
             QString("the tool point is 100 mm from the wrist, outside its reach of 10 to 70 mm"));
    RobotProfile limited = p;
    limited.wrist->theta3MaxRad = 0.5;
    QCOMPARE(int(Kinematics(limited).wristInverse(target).reach), int(WristReach::Theta3Limit));
    limited = p;
    limited.wrist->theta4MinRad = -0.2;
    const WristSolution one = Kinematics(limited).wristInverse(target);
    QVERIFY(one.branches[0] && !one.branches[1]);
    limited.wrist->theta4MaxRad = 0.1;
    QCOMPARE(int(Kinematics(limited).wristInverse(target).reach), int(WristReach::Theta4Limit));
}

QTEST_APPLESS_MAIN(TstKinematics)
#include "tst_kinematics.moc"
