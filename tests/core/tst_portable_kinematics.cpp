// Tests of the portable IK/FK header against the thesis' worked example (§7.1) and round trips.
#include "core/portable/delta_kinematics.h"
#include "core/profile/robot_profile.h"

#include <QtTest>
#include <cmath>

using namespace delta;

class TstPortableKinematics : public QObject {
    Q_OBJECT
private slots:
    void thesisSetPoints_data();
    void thesisSetPoints();
    void forwardInvertsInverse();
};

void TstPortableKinematics::thesisSetPoints_data() {
    QTest::addColumn<int>("column");
    QTest::addColumn<double>("expectedCounts");
    QTest::addColumn<double>("reached");
    QTest::addColumn<double>("errorPercent");
    // Set points from the thesis' MATLAB script, eq. 5.8–5.10 × ER (eq. 6.1), worked by hand:
    // A: (520 − sqrt(230² − 150²) − 100) × 10000/163.
    const double er = 10000.0 / 163.0;
    QTest::newRow("A") << 0 << (420.0 - std::sqrt(230.0 * 230 - 150.0 * 150)) * er << 14430.0 << 4.25;
    QTest::newRow("B") << 1 << (420.0 - std::sqrt(230.0 * 230 - 135.0 * 135 - 80.0 * 80)) * er << 15350.0 << 0.65;
    QTest::newRow("C") << 2 << (410.0 - std::sqrt(230.0 * 230 - 130.0 * 130 - 86.0 * 86)) * er << 14146.0 << 4.27;
}

void TstPortableKinematics::thesisSetPoints() {
    QFETCH(int, column);
    QFETCH(double, expectedCounts);
    QFETCH(double, reached);
    QFETCH(double, errorPercent);
    const RobotProfile profile = RobotProfile::thesisPrototype();
    const auto g = profile.geometry<double>();
    double drop[3];
    QVERIFY(portable::inverse(g, 0.0, 0.0, 100.0, drop));
    const double counts = drop[column] * profile.columns[column].countsPerMm;
    QVERIFY2(std::abs(counts - expectedCounts) < 1.0, qPrintable(QString::number(counts)));
    // Eq. 7.1 with the thesis' reached positions gives its published percentages.
    const double err = (std::round(counts) - reached) / std::round(counts) * 100.0;
    QCOMPARE(std::round(err * 100.0) / 100.0, errorPercent);
}

void TstPortableKinematics::forwardInvertsInverse() {
    const auto g = RobotProfile::thesisPrototype().geometry<double>();
    const portable::ForwardSolver<double> fk(g);
    QVERIFY(fk.valid);
    const double p[3] = {12.5, -20.25, 80.0};
    double drop[3];
    QVERIFY(portable::inverse(g, p[0], p[1], p[2], drop));
    double x, y, z;
    QVERIFY(fk.solve(drop, x, y, z));
    QVERIFY(std::abs(x - p[0]) < 1e-9);
    QVERIFY(std::abs(y - p[1]) < 1e-9);
    QVERIFY(std::abs(z - p[2]) < 1e-9);
}

QTEST_APPLESS_MAIN(TstPortableKinematics)
#include "tst_portable_kinematics.moc"
