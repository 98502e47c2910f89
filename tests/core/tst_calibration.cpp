// Tests of the accuracy report (thesis eq. 7.1, 7.2) and the Levenberg–Marquardt geometry calibration.
#include "core/calibration/accuracy.h"
#include "core/calibration/calibration.h"
#include "core/portable/delta_kinematics.h"

#include <QtTest>

#include <cmath>
#include <random>

using namespace delta;

namespace {

// The robot as it really is: the prototype moved by a few mm, as a perturbed build would be.
RobotProfile perturbed() {
    RobotProfile p = RobotProfile::thesisPrototype();
    p.columns[0].axisXMm += 2.0;
    p.columns[0].heightMm -= 3.0;
    p.columns[1].axisYMm -= 2.5;
    p.columns[1].linkMm += 1.5;
    p.columns[2].axisXMm += 1.8;
    p.columns[2].linkMm -= 2.0;
    p.columns[2].heightMm += 2.2;
    return p;
}

// Counts the real robot holds at a target when commanded through the *nominal* profile, and
// where it then really is: the true FK of those counts.
CalibrationPoint measure(const RobotProfile& nominal, const RobotProfile& truth, const Eigen::Vector3d& target) {
    const auto g = nominal.geometry<double>();
    double drop[3];
    bool ok = portable::inverse(g, target.x(), target.y(), target.z(), drop);
    Q_ASSERT(ok);
    CalibrationPoint pt;
    for (int c = 0; c < 3; ++c)
        pt.counts[c] = std::round(drop[c] * nominal.columns[c].countsPerMm);
    ok = predictPosition(truth, pt.counts, pt.measured);
    Q_ASSERT(ok);
    return pt;
}

std::vector<Eigen::Vector3d> spreadTargets(int n, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> xy(-45, 45), z(40, 160);
    std::vector<Eigen::Vector3d> t;
    for (int i = 0; i < n; ++i)
        t.emplace_back(xy(rng), xy(rng), z(rng));
    return t;
}

} // namespace

class TstCalibration : public QObject {
    Q_OBJECT
private slots:
    void setPointErrorMatchesThesis();
    void meanSquareMatchesThesis();
    void recoversPerturbedGeometry();
    void refusesIllConditioned();
    void refusesTooFewPoints();
    void refusesNothingToFit();
    void calibratedPathBesideOriginal();
};

void TstCalibration::setPointErrorMatchesThesis() {
    // Thesis §7.1: set point A 15070 (worked from eq. 5.8), reached 14430 → 4.25 %.
    QCOMPARE(std::round(setPointErrorPercent(15070, 14430) * 100) / 100, 4.25);
    QCOMPARE(setPointErrorPercent(100, 100), 0.0);
    QVERIFY(setPointErrorPercent(100, 110) < 0);
}

void TstCalibration::meanSquareMatchesThesis() {
    // The thesis' five errors (cm) per axis give Sx 0.65, Sy 0.95, Sz 0.05 (eq. 7.2).
    const double ex[5] = {-0.7, -1.5, 0.5, 0.5, -0.1}, ey[5] = {1.5, -0.5, 1, -0.5, -1}, ez[5] = {0.5, 0, 0, 0, 0};
    std::vector<AccuracySample> samples;
    for (int i = 0; i < 5; ++i) {
        AccuracySample s;
        s.target = {0, 0, 100};
        s.measured = s.target + Eigen::Vector3d(ex[i], ey[i], ez[i]);
        s.setPointCounts = {1, 1, 1};
        s.reachedCounts = {1, 1, 1};
        samples.push_back(s);
    }
    const AccuracyReport r = accuracyReport(samples);
    QCOMPARE(r.rows.size(), size_t(5));
    QVERIFY(std::abs(r.meanSquareMm2.x() - 0.65) < 1e-12);
    QVERIFY(std::abs(r.meanSquareMm2.y() - 0.95) < 1e-12);
    QVERIFY(std::abs(r.meanSquareMm2.z() - 0.05) < 1e-12);
    QVERIFY(formatAccuracyReport(samples, r).find("Sx 0.65000") != std::string::npos);
}

void TstCalibration::recoversPerturbedGeometry() {
    const RobotProfile nominal = RobotProfile::thesisPrototype();
    const RobotProfile truth = perturbed();
    std::vector<CalibrationPoint> points;
    for (const Eigen::Vector3d& t : spreadTargets(15, 7))
        points.push_back(measure(nominal, truth, t));

    CalibrationOptions opt;
    opt.fit = {true, true, true, true, false};
    const CalibrationResult r = calibrate(nominal, points, opt);
    QVERIFY2(r.accepted, r.refusal.c_str());
    qInfo("calibration: RMS %.4f mm -> %.4f mm, condition %.3g, %d iterations", r.rmsBeforeMm, r.rmsAfterMm,
          r.condition, r.iterations);
    QVERIFY(r.rmsBeforeMm > 1.0);
    QVERIFY2(r.rmsAfterMm < r.rmsBeforeMm / 10, qPrintable(QString::number(r.rmsAfterMm)));
    QCOMPARE(r.parameters.size(), size_t(12));
    // Encoder quantisation (1/61 mm) limits how close the fit gets; the true values lie within a few σ.
    for (const ParameterEstimate& e : r.parameters) {
        const double trueValue = calibParamValue(truth.columns[size_t(e.column)], e.param);
        QVERIFY2(
            std::abs(e.after - trueValue) < 0.5,
            qPrintable(
                QString("%1 %2: %3 vs %4").arg(e.column).arg(calibParamName(e.param)).arg(e.after).arg(trueValue)));
        QVERIFY(e.sigma > 0 && std::isfinite(e.sigma));
    }
    // Accuracy after: commanding through the fitted profile lands on the targets.
    std::vector<AccuracySample> after;
    for (const Eigen::Vector3d& t : defaultAccuracyTargets()) {
        const CalibrationPoint pt = measure(r.profile, truth, t);
        AccuracySample s;
        s.target = t;
        s.measured = pt.measured;
        after.push_back(s);
    }
    const AccuracyReport rep = accuracyReport(after);
    QVERIFY2(rep.meanSquareMm2.maxCoeff() <= 0.01, formatAccuracyReport(after, rep).c_str());
}

void TstCalibration::refusesIllConditioned() {
    // Every point on one vertical line: column positions and link lengths cannot be separated.
    const RobotProfile nominal = RobotProfile::thesisPrototype();
    const RobotProfile truth = perturbed();
    std::vector<CalibrationPoint> points;
    for (int i = 0; i < 15; ++i)
        points.push_back(measure(nominal, truth, {5, 5, 40.0 + 8.0 * i}));
    const CalibrationResult r = calibrate(nominal, points);
    QVERIFY(!r.accepted);
    QVERIFY2(r.refusal.rfind("ill-conditioned fit", 0) == 0, r.refusal.c_str());
    QVERIFY(r.refusal.find("cannot be told apart") != std::string::npos);
}

void TstCalibration::refusesTooFewPoints() {
    const RobotProfile nominal = RobotProfile::thesisPrototype();
    std::vector<CalibrationPoint> points;
    for (const Eigen::Vector3d& t : spreadTargets(3, 1))
        points.push_back(measure(nominal, perturbed(), t));
    const CalibrationResult r = calibrate(nominal, points);
    QVERIFY(!r.accepted);
    QCOMPARE(QString::fromStdString(r.refusal), QString("12 parameters need more than 4 measured points; got 3"));
    QCOMPARE(r.profile, nominal);
}

void TstCalibration::refusesNothingToFit() {
    CalibrationOptions opt;
    opt.fit = {false, false, false, false, false};
    const CalibrationResult r = calibrate(RobotProfile::thesisPrototype(), {}, opt);
    QVERIFY(!r.accepted);
    QCOMPARE(QString::fromStdString(r.refusal), QString("no parameters selected to fit"));
}

void TstCalibration::calibratedPathBesideOriginal() {
    QCOMPARE(QString::fromStdString(calibratedProfilePath("/x/robot.json")), QString("/x/robot.calibrated.json"));
    QCOMPARE(QString::fromStdString(calibratedProfilePath("robot")), QString("robot.calibrated.json"));
}

QTEST_APPLESS_MAIN(TstCalibration)
#include "tst_calibration.moc"
