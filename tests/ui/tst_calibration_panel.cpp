// CalibrationPanel offscreen: editable targets, eq. 7.1/7.2 report from entered positions, plots, fit with refusal,
// save beside the profile, a run on the simulated robot.
#include "ui/calibration/calibration_panel.h"

#include "core/calibration/measurement_plan.h"
#include "core/calibration/true_geometry.h"
#include "core/kinematics/kinematics.h"
#include "device/robot_session.h"
#include "device/sim_transport.h"

#include <QChart>
#include <QFileInfo>
#include <QLabel>
#include <QPushButton>
#include <QScatterSeries>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QTest>

using namespace delta;
using namespace delta::ui;

namespace {

RobotProfile perturbed() {
    RobotProfile p = RobotProfile::thesisPrototype();
    const double d[3][4] = {{1.2, -0.8, 1.5, -1.1}, {-0.6, 1.4, -1.3, 0.9}, {0.9, 0.7, 0.8, 1.6}};
    for (int c = 0; c < kColumnCount; ++c) {
        p.columns[c].axisXMm += d[c][0];
        p.columns[c].axisYMm += d[c][1];
        p.columns[c].heightMm += d[c][2];
        p.columns[c].linkMm += d[c][3];
    }
    return p;
}

// What a robot with the `truth` geometry reaches when sent to each target through `nominal`:
// the nominal set points, held exactly, measured where the true geometry puts them.
std::vector<AccuracySample> run(const RobotProfile& nominal, const RobotProfile& truth,
                                const std::vector<Eigen::Vector3d>& targets) {
    std::vector<AccuracySample> out;
    const Kinematics kin(nominal);
    for (const Eigen::Vector3d& t : targets) {
        AccuracySample s;
        s.target = t;
        const auto counts = kin.inverseCounts(t);
        for (int c = 0; c < kColumnCount; ++c)
            s.setPointCounts[c] = s.reachedCounts[c] = double((*counts)[c]);
        predictPosition(truth, s.reachedCounts, s.measured);
        out.push_back(s);
    }
    return out;
}

} // namespace

class TstCalibrationPanel : public QObject {
    Q_OBJECT
private slots:
    void targetsDefaultToTheThesisFiveAndAreEditable() {
        CalibrationPanel panel(nullptr, RobotProfile::thesisPrototype(), {});
        QCOMPARE(panel.targets(), defaultAccuracyTargets());
        QVERIFY(!panel.runButton()->isEnabled()); // no robot
        panel.targetTable()->item(1, 2)->setText(QStringLiteral("90"));
        QCOMPARE(panel.targets()[1].z(), 90.0);
        panel.usePlan();
        QVERIFY(panel.targets().size() >= 5 && panel.targets().size() <= 15);
        panel.resetTargets();
        QCOMPARE(panel.targets().size(), size_t(5));
    }

    void reportFollowsTheEnteredPositions() {
        const RobotProfile nominal = RobotProfile::thesisPrototype();
        CalibrationPanel panel(nullptr, nominal, {});
        const std::vector<AccuracySample> samples = run(nominal, perturbed(), defaultAccuracyTargets());
        panel.setResults(samples, std::vector<bool>(samples.size(), true));
        QVERIFY(panel.report());
        const AccuracyReport expected = accuracyReport(samples);
        for (int k = 0; k < 3; ++k)
            QVERIFY(std::abs(panel.report()->meanSquareMm2[k] - expected.meanSquareMm2[k]) < 1e-5);
        QVERIFY(panel.report()->rmsMm > 0.5); // a mm-sized perturbation shows

        // The plots hold every target and every reached point.
        const auto xy = panel.xyChart()->series(), xz = panel.xzChart()->series();
        QCOMPARE(xy.size(), 2);
        QCOMPARE(static_cast<QScatterSeries*>(xy[0])->count(), 5);
        QCOMPARE(static_cast<QScatterSeries*>(xz[1])->count(), 5);
        QCOMPARE(static_cast<QScatterSeries*>(xz[1])->at(0).y(), samples[0].measured.z());

        // Typing a measured position that equals its target removes that row's error.
        QTableWidget* t = panel.resultTable();
        for (int k = 0; k < 3; ++k)
            t->item(0, 9 + k)->setText(QString::number(samples[0].target[k], 'f', 3));
        QVERIFY(panel.report()->rows[0].error.norm() < 1e-3);
        // A row without a measured position is left out of the report.
        t->item(1, 9)->setText(QString());
        QCOMPARE(panel.report()->rows.size(), size_t(4));
    }

    void fitIsAcceptedAndSavedBesideTheProfile() {
        QTemporaryDir dir;
        const QString profilePath = dir.filePath(QStringLiteral("robot.json"));
        const RobotProfile nominal = RobotProfile::thesisPrototype();
        QVERIFY(saveProfileFile(nominal, profilePath.toStdString()).empty());
        const RobotProfile truth = perturbed();
        CalibrationPanel panel(nullptr, nominal, profilePath);
        const std::vector<AccuracySample> samples = run(nominal, truth, measurementPlan(nominal));
        panel.setResults(samples, std::vector<bool>(samples.size(), true));
        QVERIFY(!panel.saveButton()->isEnabled());
        QSignalSpy calibrated(&panel, &CalibrationPanel::calibrated);
        panel.calibrateButton()->click();
        QCOMPARE(calibrated.count(), 1);
        QVERIFY2(panel.lastFit()->accepted, panel.lastFit()->refusal.c_str());
        QVERIFY(panel.lastFit()->rmsAfterMm < 0.01 * panel.lastFit()->rmsBeforeMm);
        QCOMPARE(panel.parameterTable()->rowCount(), 12);
        QVERIFY(panel.saveButton()->isEnabled());
        QSignalSpy saved(&panel, &CalibrationPanel::saved);
        panel.saveButton()->click();
        QCOMPARE(saved.count(), 1);
        const QString savedPath = saved.first().first().toString();
        QCOMPARE(QFileInfo(savedPath).fileName(), QStringLiteral("robot.calibrated.json"));
        const ProfileLoad load = loadProfileFile(savedPath.toStdString());
        QVERIFY(load.profile);
        for (int c = 0; c < kColumnCount; ++c)
            QVERIFY(std::abs(load.profile->columns[c].linkMm - truth.columns[c].linkMm) < 0.05);
        // The original is unchanged.
        const ProfileLoad original = loadProfileFile(profilePath.toStdString());
        QVERIFY(original.profile);
        for (int c = 0; c < kColumnCount; ++c)
            QCOMPARE(original.profile->columns[c].linkMm, nominal.columns[c].linkMm);
    }

    void refusalIsShownAndNothingCanBeSaved() {
        QTemporaryDir dir;
        const QString profilePath = dir.filePath(QStringLiteral("robot.json"));
        const RobotProfile nominal = RobotProfile::thesisPrototype();
        CalibrationPanel panel(nullptr, nominal, profilePath);
        std::vector<AccuracySample> samples = run(nominal, perturbed(), defaultAccuracyTargets());
        samples.resize(3); // 9 residuals for 12 parameters
        panel.setResults(samples, std::vector<bool>(samples.size(), true));
        panel.calibrateNow();
        QVERIFY(!panel.lastFit()->accepted);
        QVERIFY(!panel.saveButton()->isEnabled());
        QVERIFY(!panel.saveCalibrated());
        QVERIFY(!QFileInfo::exists(dir.filePath(QStringLiteral("robot.calibrated.json"))));
        QVERIFY(panel.findChildren<QLabel*>().size() > 0);
        bool shown = false;
        for (const QLabel* l : panel.findChildren<QLabel*>())
            shown =
                shown || l->text().contains(QStringLiteral("Refused: 12 parameters need more than 4 measured points"));
        QVERIFY(shown);
    }

    void runOnTheSimulatedRobotReadsTheTruePosition() {
        const RobotProfile nominal = RobotProfile::thesisPrototype();
        device::RobotSession session(nominal);
        QSignalSpy up(&session, &device::RobotSession::connected);
        QVERIFY(session.connectTo(QStringLiteral("sim")));
        QVERIFY(up.wait(20000) || up.count() == 1);
        CalibrationPanel panel(&session, nominal, {});
        // The truth is the simulated plant's geometry (the app's calibration dock does the same).
        auto* sim = qobject_cast<device::SimTransport*>(session.transport());
        QVERIFY(sim && sim->robot());
        const RobotProfile truth = profileWithTrueGeometry(nominal, sim->robot()->plant().params());
        // The in-process robot is built to the nominal profile.
        for (int c = 0; c < kColumnCount; ++c) {
            QCOMPARE(truth.columns[c].axisXMm, nominal.columns[c].axisXMm);
            QCOMPARE(truth.columns[c].linkMm, nominal.columns[c].linkMm);
            QVERIFY(std::abs(truth.columns[c].countsPerMm - nominal.columns[c].countsPerMm) < 1e-3);
        }
        panel.setTrueGeometry(truth);
        panel.setTargets({{0, 0, 100}, {20, -10, 120}});
        QSignalSpy finished(&panel, &CalibrationPanel::runFinished);
        QVERIFY(panel.runButton()->isEnabled());
        panel.runButton()->click();
        QVERIFY2(finished.wait(180000) || finished.count() == 1, qPrintable(panel.statusText()));
        QCOMPARE(panel.resultTable()->rowCount(), 2);
        QVERIFY(panel.report());
        QCOMPARE(panel.report()->rows.size(), size_t(2));
        // The firmware holds its set points within a few counts: the true position is within a
        // fraction of a millimetre of the target, and eq. 7.1 within a fraction of a percent.
        QVERIFY2(panel.report()->rmsMm < 0.3, qPrintable(QString::number(panel.report()->rmsMm)));
        for (const AccuracyRow& r : panel.report()->rows)
            for (double e : r.columnErrorPercent)
                QVERIFY(std::abs(e) < 0.5);
    }
};

QTEST_MAIN(TstCalibrationPanel)
#include "tst_calibration_panel.moc"
