// End-to-end calibration on deltasim with a perturbed true geometry: accuracy before, fit from ≤ 15 points, M665 +
// M500, accuracy after.
//
// The "measurement" is what a perfect external gauge would give: the plant's true effector
// position, i.e. FK of the runner counts the firmware reports (M114) on the true geometry that
// deltasim wrote with --dump-params. Everything else goes the way a user would: the device layer on
// the real pty, targets commanded through the nominal profile, the fitted geometry pushed to the
// firmware with M665 and stored with M500, then the same targets again.
#include "sim_session.h"

#include "core/calibration/accuracy.h"
#include "core/calibration/calibration.h"
#include "core/calibration/measurement_plan.h"
#include "core/calibration/true_geometry.h"
#include "core/kinematics/kinematics.h"
#include "device/robot_session.h"

#include <QFile>
#include <QSignalSpy>
#include <QTest>

#include <cmath>
#include <cstdio>

using namespace delta;
using namespace delta::device;

namespace {

constexpr double kFeedMmPerS = 15;
constexpr int kMoveTimeoutMs = 120000;
constexpr int kConnectMs = 10000;
const char* const kSeed = "7";
const char* const kPerturbMm = "3";

// The true geometry from deltasim's --dump-params file, read by core (loadTrueGeometry): axes,
// heights, links, effector offsets, and counts per mm = encoderCountsPerRev / encoderPulleyCircumferenceMm.
bool readTrueGeometry(const QString& path, RobotProfile& profile, QString* error) {
    Error why;
    const std::optional<RobotProfile> truth = loadTrueGeometry(path.toStdString(), profile, &why);
    if (!truth) {
        *error = QString::fromStdString(why.toString());
        return false;
    }
    profile = *truth;
    return true;
}

std::array<double, kColumnCount> countsOf(const RobotPosition& p) {
    return {double(p.counts[0]), double(p.counts[1]), double(p.counts[2])};
}

// Moves to p and reads where the plant really is; false (with the reason) when the move fails.
bool visit(RobotSession& s, const RobotProfile& truth, const Eigen::Vector3d& p,
           std::array<double, kColumnCount>& counts, Eigen::Vector3d& measured, QString* error) {
    const Result r = s.moveTo(p.x(), p.y(), p.z(), kFeedMmPerS);
    if (!r) {
        *error = r.message();
        return false;
    }
    if (!settled(s, kMoveTimeoutMs)) {
        *error = QStringLiteral("move to (%1, %2, %3) did not finish (state %4)")
                     .arg(p.x())
                     .arg(p.y())
                     .arg(p.z())
                     .arg(QString::fromLatin1(robotStateName(s.state())));
        return false;
    }
    counts = countsOf(s.position());
    if (!predictPosition(truth, counts, measured)) {
        *error = QStringLiteral("no FK on the true geometry for the counts at (%1, %2, %3)")
                     .arg(p.x())
                     .arg(p.y())
                     .arg(p.z());
        return false;
    }
    return true;
}

// One accuracy pass: the targets as commanded through `commandProfile` (the set points of eq. 7.1).
bool accuracyPass(RobotSession& s, const RobotProfile& commandProfile, const RobotProfile& truth,
                  const std::vector<Eigen::Vector3d>& targets, std::vector<AccuracySample>& samples, QString* error) {
    const Kinematics kin(commandProfile);
    samples.clear();
    for (const Eigen::Vector3d& t : targets) {
        AccuracySample sample;
        sample.target = t;
        const auto setPoints = kin.inverseCounts(t);
        if (!setPoints) {
            *error = QStringLiteral("target (%1, %2, %3) has no IK").arg(t.x()).arg(t.y()).arg(t.z());
            return false;
        }
        for (int c = 0; c < kColumnCount; ++c)
            sample.setPointCounts[c] = double((*setPoints)[c]);
        if (!visit(s, truth, t, sample.reachedCounts, sample.measured, error))
            return false;
        samples.push_back(sample);
    }
    return true;
}

} // namespace

class TstCalibrationE2e : public QObject {
    Q_OBJECT
private slots:
    void perturbedGeometryIsCalibrated() {
        QTemporaryDir dir;
        const QString truthFile = dir.filePath(QStringLiteral("true.params"));
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--fast"), QStringLiteral("--perturb"), QLatin1String(kSeed),
                            QStringLiteral("--perturb-mm"), QLatin1String(kPerturbMm), QStringLiteral("--dump-params"),
                            truthFile},
                           &error),
                 qPrintable(error));

        const RobotProfile nominal = RobotProfile::thesisPrototype();
        RobotProfile truth = nominal;
        QVERIFY2(readTrueGeometry(truthFile, truth, &error), qPrintable(error));
        double largestOffset = 0;
        for (int c = 0; c < kColumnCount; ++c) {
            const ColumnProfile &n = nominal.columns[c], &t = truth.columns[c];
            for (double d :
                 {t.axisXMm - n.axisXMm, t.axisYMm - n.axisYMm, t.heightMm - n.heightMm, t.linkMm - n.linkMm})
                largestOffset = std::max(largestOffset, std::abs(d));
        }
        qInfo("true geometry differs from the nominal by up to %.3f mm (seed %s, ±%s mm)", largestOffset, kSeed,
              kPerturbMm);
        QVERIFY2(largestOffset > 1.0, "the perturbation should move the geometry by more than 1 mm");

        // ---- accuracy before: the nominal profile commands the firmware's nominal geometry ----
        std::vector<AccuracySample> before, after;
        const std::vector<Eigen::Vector3d> targets = defaultAccuracyTargets();
        {
            RobotSession session(nominal);
            QVERIFY(connectSession(session, sim.linkPath(), kConnectMs));
            QVERIFY2(homeAndSettle(session, &error, kMoveTimeoutMs), qPrintable(error));
            QVERIFY2(accuracyPass(session, nominal, truth, targets, before, &error), qPrintable(error));

            // ---- calibration points: at most 15, spread by the plan ----
            const std::vector<Eigen::Vector3d> plan = measurementPlan(nominal);
            QVERIFY(plan.size() >= 5 && plan.size() <= 15);
            std::vector<CalibrationPoint> points;
            for (const Eigen::Vector3d& p : plan) {
                CalibrationPoint cp;
                QVERIFY2(visit(session, truth, p, cp.counts, cp.measured, &error), qPrintable(error));
                points.push_back(cp);
            }
            CalibrationOptions options;
            options.fit = {true, true, true, true, false};
            const CalibrationResult fit = calibrate(nominal, points, options);
            qInfo("calibration from %d points: RMS %.4f mm before, %.4f mm after, condition %.3g, %d iterations",
                  int(points.size()), fit.rmsBeforeMm, fit.rmsAfterMm, fit.condition, fit.iterations);
            for (const ParameterEstimate& e : fit.parameters) {
                const ColumnProfile& t = truth.columns[e.column];
                const double trueValue = e.param == CalibParam::AxisX    ? t.axisXMm
                                         : e.param == CalibParam::AxisY  ? t.axisYMm
                                         : e.param == CalibParam::Height ? t.heightMm
                                                                         : t.linkMm;
                qInfo("  %s %-9s nominal %9.3f  fitted %9.3f ± %.3f  true %9.3f", kColumnNames[e.column],
                      calibParamName(e.param), e.before, e.after, e.sigma, trueValue);
            }
            QVERIFY2(fit.accepted, fit.refusal.c_str());
            QVERIFY(fit.rmsAfterMm < fit.rmsBeforeMm / 10);

            // ---- the user pushes the fitted geometry to the firmware and stores it ----
            QSignalSpy failures(&session, &RobotSession::commandFailed);
            for (int c = 0; c < kColumnCount; ++c) {
                const ColumnProfile& col = fit.profile.columns[c];
                const Result r =
                    session.setColumnGeometry(c, col.axisXMm, col.axisYMm, col.heightMm, col.linkMm, col.countsPerMm);
                QVERIFY2(r, qPrintable(r.message()));
            }
            QVERIFY(session.storeSettings());
            QVERIFY(settled(session, 10000));
            QVERIFY2(failures.isEmpty(), failures.isEmpty() ? "" : qPrintable(failures.first().at(1).toString()));
            session.disconnectFromRobot();

            // ---- a new session on the fitted profile, as after loading the calibrated profile ----
            RobotSession calibrated(fit.profile);
            QVERIFY(connectSession(calibrated, sim.linkPath(), kConnectMs));
            QSignalSpy settings(&calibrated, &RobotSession::settingsReported);
            QVERIFY(settled(calibrated, 10000));
            QVERIFY(calibrated.requestSettings());
            QVERIFY(settings.wait(10000) || settings.count() == 1);
            const QStringList lines = settings.first().first().toStringList();
            const QString expectA = QStringLiteral("M665 C0 X%1 Y%2")
                                        .arg(fit.profile.columns[0].axisXMm, 0, 'f', 3)
                                        .arg(fit.profile.columns[0].axisYMm, 0, 'f', 3);
            QVERIFY2(lines.filter(expectA).size() == 1, qPrintable(lines.join(QLatin1Char('\n'))));
            QVERIFY2(homeAndSettle(calibrated, &error, kMoveTimeoutMs), qPrintable(error));
            QVERIFY2(accuracyPass(calibrated, fit.profile, truth, targets, after, &error), qPrintable(error));
        }

        const AccuracyReport reportBefore = accuracyReport(before);
        const AccuracyReport reportAfter = accuracyReport(after);
        std::printf("accuracy before calibration (nominal profile on a perturbed robot):\n%s",
                    formatAccuracyReport(before, reportBefore).c_str());
        std::printf("accuracy after calibration (fitted geometry in the firmware, M665 + M500):\n%s",
                    formatAccuracyReport(after, reportAfter).c_str());
        std::fflush(stdout);
        for (int axis = 0; axis < 3; ++axis) {
            const double b = reportBefore.meanSquareMm2[axis], a = reportAfter.meanSquareMm2[axis];
            const QByteArray what = QByteArray("axis ") + "XYZ"[axis] + ": mean square " +
                                    QByteArray::number(b, 'g', 4) + " mm² before, " + QByteArray::number(a, 'g', 4) +
                                    " mm² after";
            QVERIFY2(a <= 0.01, what.constData());
            QVERIFY2(a * 10 <= b, what.constData());
        }
    }
};

QTEST_GUILESS_MAIN(TstCalibrationE2e)
#include "tst_calibration_e2e.moc"
