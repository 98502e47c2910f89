// measurementPlan: count, every point inside the workspace with its margin, spread, determinism, and a well-conditioned
// fit from it.
#include "core/calibration/calibration.h"
#include "core/calibration/measurement_plan.h"
#include "core/kinematics/kinematics.h"

#include <QTest>

using namespace delta;

class TstMeasurementPlan : public QObject {
    Q_OBJECT
private slots:
    void fifteenPointsInsideWithTheirMargin() {
        const RobotProfile p = RobotProfile::thesisPrototype();
        MeasurementPlanOptions o;
        const std::vector<Eigen::Vector3d> plan = measurementPlan(p, o);
        QCOMPARE(plan.size(), size_t(15));
        const Kinematics kin(p);
        for (const Eigen::Vector3d& q : plan) {
            QVERIFY(q.z() >= o.minZMm && q.z() <= o.maxZMm);
            for (int k = 0; k < 3; ++k)
                for (double s : {-1.0, 1.0}) {
                    Eigen::Vector3d e = q;
                    e[k] += s * o.marginMm;
                    QVERIFY(kin.check(e).reach == Reach::Ok);
                }
        }
        double closest = 1e9, zLo = 1e9, zHi = -1e9;
        for (size_t i = 0; i < plan.size(); ++i) {
            zLo = std::min(zLo, plan[i].z());
            zHi = std::max(zHi, plan[i].z());
            for (size_t j = i + 1; j < plan.size(); ++j)
                closest = std::min(closest, (plan[i] - plan[j]).norm());
        }
        qInfo("closest pair %.1f mm, Z %.0f..%.0f mm", closest, zLo, zHi);
        QVERIFY(closest > 40);
        QVERIFY(zHi - zLo > 120);
        QCOMPARE(measurementPlan(p, o), plan);
    }

    void badOptionsGiveNoPoints() {
        MeasurementPlanOptions o;
        o.count = 0;
        QVERIFY(measurementPlan(RobotProfile::thesisPrototype(), o).empty());
        o.count = 5;
        o.minZMm = 900;
        o.maxZMm = 1000;
        QVERIFY(measurementPlan(RobotProfile::thesisPrototype(), o).empty());
    }

    void planGivesAWellConditionedFit() {
        const RobotProfile nominal = RobotProfile::thesisPrototype();
        RobotProfile truth = nominal;
        truth.columns[0].axisXMm += 2;
        truth.columns[1].heightMm -= 2.5;
        truth.columns[2].linkMm += 1.5;
        truth.columns[2].axisYMm -= 1;
        const Kinematics trueKin(truth);
        std::vector<CalibrationPoint> points;
        for (const Eigen::Vector3d& q : measurementPlan(nominal)) {
            const auto drops = trueKin.inverse(q);
            QVERIFY(drops);
            CalibrationPoint cp;
            for (int c = 0; c < kColumnCount; ++c)
                cp.counts[c] = (*drops)[c] * truth.columns[c].countsPerMm;
            cp.measured = q;
            points.push_back(cp);
        }
        const CalibrationResult r = calibrate(nominal, points);
        QVERIFY2(r.accepted, r.refusal.c_str());
        qInfo("condition %.3g, RMS %.4f -> %.2e mm", r.condition, r.rmsBeforeMm, r.rmsAfterMm);
        QVERIFY(r.rmsAfterMm < 1e-6);
        QVERIFY(std::abs(r.profile.columns[2].linkMm - truth.columns[2].linkMm) < 1e-4);
    }
};

QTEST_GUILESS_MAIN(TstMeasurementPlan)
#include "tst_measurement_plan.moc"
