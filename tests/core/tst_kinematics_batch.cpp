// Tests of the batched SIMD IK/FK: equal to the portable scalar solvers bit for bit (float and double), NaN and counts
// where unreachable.
#include "core/kinematics/batch.h"

#include <QtTest>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

using namespace delta;

namespace {

RobotProfile asymmetric() {
    RobotProfile p = RobotProfile::thesisPrototype();
    p.columns[0].linkMm = 236;
    p.columns[1].linkMm = 221;
    p.columns[1].heightMm = 531;
    p.columns[0].effectorOffsetYMm = 21;
    p.columns[1].effectorOffsetXMm = 18;
    p.columns[2].effectorOffsetXMm = -17.5;
    return p;
}

template <typename T> bool sameBits(T a, T b) {
    if (std::isnan(a) && std::isnan(b))
        return true;
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

template <typename T> void compareWithScalar(const RobotProfile& profile, std::size_t n, unsigned seed) {
    const BatchKinematics batch(profile);
    const auto g = profile.geometry<T>();
    const portable::ForwardSolver<T> fk(g);
    std::mt19937_64 rng(seed);
    // Wide enough that a good share of the poses is out of reach.
    std::uniform_real_distribution<double> xy(-260, 260), zz(-20, 420);
    std::vector<T> x(n), y(n), z(n), a(n), b(n), c(n), fx(n), fy(n), fz(n);
    for (std::size_t i = 0; i < n; ++i) {
        x[i] = T(xy(rng));
        y[i] = T(xy(rng));
        z[i] = T(zz(rng));
    }
    const std::size_t badIk = batch.inverse(n, x.data(), y.data(), z.data(), a.data(), b.data(), c.data());
    std::size_t expectBadIk = 0;
    for (std::size_t i = 0; i < n; ++i) {
        T d[3];
        const bool ok = portable::inverse(g, x[i], y[i], z[i], d);
        if (!ok) {
            ++expectBadIk;
            QVERIFY(std::isnan(a[i]) || std::isnan(b[i]) || std::isnan(c[i]));
            continue;
        }
        QVERIFY2(sameBits(a[i], d[0]) && sameBits(b[i], d[1]) && sameBits(c[i], d[2]),
                 qPrintable(QString("pose %1: batch %2 %3 %4, scalar %5 %6 %7")
                                .arg(i)
                                .arg(double(a[i]), 0, 'g', 17)
                                .arg(double(b[i]), 0, 'g', 17)
                                .arg(double(c[i]), 0, 'g', 17)
                                .arg(double(d[0]), 0, 'g', 17)
                                .arg(double(d[1]), 0, 'g', 17)
                                .arg(double(d[2]), 0, 'g', 17)));
    }
    QCOMPARE(badIk, expectBadIk);
    if (n > 100)
        QVERIFY(expectBadIk > 0 && expectBadIk < n);
    // FK of the drops (NaN inputs give NaN outputs, counted as failures).
    const std::size_t badFk = batch.forward(n, a.data(), b.data(), c.data(), fx.data(), fy.data(), fz.data());
    std::size_t expectBadFk = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const T d[3] = {a[i], b[i], c[i]};
        T px, py, pz;
        if (!fk.solve(d, px, py, pz)) {
            ++expectBadFk;
            QVERIFY(std::isnan(fz[i]));
            continue;
        }
        QVERIFY2(sameBits(fx[i], px) && sameBits(fy[i], py) && sameBits(fz[i], pz),
                 qPrintable(QString("pose %1").arg(i)));
    }
    QCOMPARE(badFk, expectBadFk);
}

} // namespace

class TstKinematicsBatch : public QObject {
    Q_OBJECT
private slots:
    void isaIsNamed();
    void equalsScalar_data();
    void equalsScalar();
    void emptyBatch();
    void collinearGeometryGivesNaN();
};

void TstKinematicsBatch::isaIsNamed() {
    const QString isa = BatchKinematics::isa();
    QVERIFY(isa == "avx512f" || isa == "avx2" || isa == "default");
    qInfo("batched kernels run the %s clone", BatchKinematics::isa());
}

void TstKinematicsBatch::equalsScalar_data() {
    QTest::addColumn<int>("profile");
    QTest::addColumn<int>("n");
    for (int n : {1, 7, 17, 1001, 20000}) {
        QTest::newRow(qPrintable(QString("prototype n=%1").arg(n))) << 0 << n;
        QTest::newRow(qPrintable(QString("asymmetric n=%1").arg(n))) << 1 << n;
    }
}

void TstKinematicsBatch::equalsScalar() {
    QFETCH(int, profile);
    QFETCH(int, n);
    const RobotProfile p = profile == 0 ? RobotProfile::thesisPrototype() : asymmetric();
    compareWithScalar<double>(p, std::size_t(n), unsigned(n) * 3u + unsigned(profile));
    compareWithScalar<float>(p, std::size_t(n), unsigned(n) * 5u + unsigned(profile));
}

void TstKinematicsBatch::emptyBatch() {
    const BatchKinematics k(RobotProfile::thesisPrototype());
    QCOMPARE(k.inverse(0, static_cast<const float*>(nullptr), nullptr, nullptr, nullptr, nullptr, nullptr),
             std::size_t(0));
    QCOMPARE(k.forward(0, static_cast<const double*>(nullptr), nullptr, nullptr, nullptr, nullptr, nullptr),
             std::size_t(0));
}

void TstKinematicsBatch::collinearGeometryGivesNaN() {
    RobotProfile p = RobotProfile::thesisPrototype();
    p.columns[1].axisXMm = 0;
    p.columns[2].axisXMm = 0;
    const BatchKinematics k(p);
    const double d[2] = {200, 210};
    double x[2], y[2], z[2];
    QCOMPARE(k.forward(2, d, d, d, x, y, z), std::size_t(2));
    QVERIFY(std::isnan(x[0]) && std::isnan(y[1]) && std::isnan(z[1]));
}

QTEST_APPLESS_MAIN(TstKinematicsBatch)
#include "tst_kinematics_batch.moc"
