// CalibrationPanel: accuracy test (targets, run, measured positions, eq. 7.1/7.2 report, XY/XZ plots) and the geometry
// fit with its refusals.
#pragma once

#include "core/calibration/accuracy.h"
#include "core/calibration/calibration.h"
#include "core/profile/robot_profile.h"

#include <QWidget>

#include <array>
#include <optional>
#include <vector>

class QCheckBox;
class QHBoxLayout;
class QLabel;
class QPushButton;
class QSplitter;
class QTabWidget;
class QTableWidget;

QT_BEGIN_NAMESPACE
class QChart;
class QScatterSeries;
QT_END_NAMESPACE

namespace delta::device {
class MeasurementRun;
class RobotSession;
} // namespace delta::device

namespace delta::ui {

class MessageLabel;

class CalibrationPanel : public QWidget {
    Q_OBJECT
public:
    // session may be null (offline: enter counts and measured positions by hand). profilePath is
    // where the profile came from: the calibrated one is saved beside it.
    CalibrationPanel(device::RobotSession* session, const RobotProfile& profile, QString profilePath,
                     QWidget* parent = nullptr);

    // ---- targets ----
    std::vector<Eigen::Vector3d> targets() const;
    void setTargets(const std::vector<Eigen::Vector3d>& targets);
    void resetTargets(); // the five of thesis §7.1
    void usePlan();      // ≤ 15 well-spread points (measurementPlan) for a calibration run

    // On deltasim: the plant's true geometry (a --dump-params file), so that a run fills the
    // measured positions with the true effector position. Cleared: the user types them.
    void setTrueGeometry(std::optional<RobotProfile> truth);
    bool hasTrueGeometry() const { return truth_.has_value(); }

    // ---- results (one row per target that was run or entered) ----
    // Sets the results to these samples (counts and set points; measured when hasMeasured).
    void setResults(const std::vector<AccuracySample>& samples, const std::vector<bool>& hasMeasured);
    std::vector<AccuracySample> samples() const; // rows with every measured cell filled
    const std::optional<AccuracyReport>& report() const { return report_; }

    // ---- calibration ----
    void setFitKinds(const std::array<bool, kCalibParamKinds>& fit);
    std::array<bool, kCalibParamKinds> fitKinds() const;
    const std::optional<CalibrationResult>& lastFit() const { return fit_; }
    QString statusText() const;

    QTableWidget* targetTable() const { return targetTable_; }
    QTableWidget* resultTable() const { return resultTable_; }
    QTableWidget* parameterTable() const { return parameterTable_; }
    QPushButton* runButton() const { return run_; }
    QPushButton* calibrateButton() const { return calibrate_; }
    QPushButton* saveButton() const { return save_; }
    QChart* xyChart() const { return xyChart_; }
    QChart* xzChart() const { return xzChart_; }

public slots:
    void runTargets();
    void recompute(); // report and plots from the result table
    void calibrateNow();
    bool saveCalibrated(); // writes calibratedProfilePath(profilePath); false with the reason in the status

signals:
    void runFinished();
    void calibrated(bool accepted);
    void saved(const QString& path);

private:
    void buildUi();
    QHBoxLayout* buildRunRow(); // the targets' buttons, the run and the status
    QHBoxLayout* buildFitRow(); // what to fit, calibrate, save
    void buildTargetTable();
    QTabWidget* buildResults(); // reached and measured, the report, the fit
    QSplitter* buildPlots();    // XY and XZ, targets and reached
    void failRun(const QString& why);
    void addResultRow(const AccuracySample& s, bool hasMeasured);
    void setStatus(const QString& text);
    void updatePlots(const std::vector<AccuracySample>& s);

    device::RobotSession* session_;
    RobotProfile profile_;
    QString profilePath_;
    std::optional<RobotProfile> truth_;
    std::optional<AccuracyReport> report_;
    std::optional<CalibrationResult> fit_;

    QTableWidget* targetTable_ = nullptr;
    QTableWidget* resultTable_ = nullptr;
    QTableWidget* reportTable_ = nullptr;
    QTableWidget* parameterTable_ = nullptr;
    QLabel* reportLabel_ = nullptr;
    QLabel* fitLabel_ = nullptr;
    MessageLabel* status_ = nullptr;
    QPushButton* run_ = nullptr;
    QPushButton* calibrate_ = nullptr;
    QPushButton* save_ = nullptr;
    std::array<QCheckBox*, 4> kindBoxes_{}; // axis (X and Y), height, link, counts per mm
    QChart* xyChart_ = nullptr;
    QChart* xzChart_ = nullptr;
    std::array<QScatterSeries*, 4> series_{}; // XY targets, XY reached, XZ targets, XZ reached

    // The run on the robot (device/measurement_run.h); null without a session.
    device::MeasurementRun* measurement_ = nullptr;
};

} // namespace delta::ui
