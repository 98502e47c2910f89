// CalibrationPanel: arranges the accuracy test and the fit; the arithmetic is core/calibration, the robot is
// device::RobotSession.
#include "ui/calibration/calibration_panel.h"

#include "core/calibration/measurement_plan.h"
#include "core/kinematics/kinematics.h"
#include "device/measurement_run.h"
#include "device/robot_session.h"
#include "ui/common/message_label.h"

#include <QChart>
#include <QChartView>
#include <QCheckBox>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPainter>
#include <QPushButton>
#include <QScatterSeries>
#include <QSplitter>
#include <QTabWidget>
#include <QTableWidget>
#include <QVBoxLayout>
#include <QValueAxis>

#include <cmath>

namespace delta::ui {

namespace {

constexpr double kRunFeedMmPerS = 20;

// Result table columns.
enum ResultColumn { kTX, kTY, kTZ, kSetA, kSetB, kSetC, kCntA, kCntB, kCntC, kMX, kMY, kMZ, kResultColumns };

// A number cell shows `decimals` but keeps the exact value (kExactRole) until someone types over
// it: reading the table back gives what was put in, not its rounded text (the report of the
// entered positions equals core's report of the same samples).
constexpr int kExactRole = Qt::UserRole;
constexpr int kDecimalsRole = Qt::UserRole + 1;

QTableWidgetItem* numberItem(double v, int decimals, bool editable) {
    auto* item = new QTableWidgetItem(QString::number(v, 'f', decimals));
    item->setData(kExactRole, v);
    item->setData(kDecimalsRole, decimals);
    item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
    if (!editable)
        item->setFlags(item->flags() & ~Qt::ItemIsEditable);
    return item;
}

std::optional<double> cellNumber(const QTableWidget* t, int row, int col) {
    const QTableWidgetItem* item = t->item(row, col);
    if (!item)
        return std::nullopt;
    const QVariant exact = item->data(kExactRole);
    if (exact.isValid() &&
        QString::number(exact.toDouble(), 'f', item->data(kDecimalsRole).toInt()) == item->text().trimmed())
        return exact.toDouble();
    bool ok = false;
    const double v = item->text().trimmed().toDouble(&ok);
    if (!ok || !std::isfinite(v))
        return std::nullopt;
    return v;
}

QChart* makeChart(const QString& title, const QString& xName, const QString& yName,
                  std::array<QScatterSeries*, 4>& series, int first) {
    auto* chart = new QChart;
    chart->setTitle(title);
    auto* targets = new QScatterSeries;
    targets->setName(QObject::tr("target"));
    targets->setMarkerSize(10);
    targets->setMarkerShape(QScatterSeries::MarkerShapeCircle);
    auto* reached = new QScatterSeries;
    reached->setName(QObject::tr("reached (measured)"));
    reached->setMarkerSize(7);
    reached->setMarkerShape(QScatterSeries::MarkerShapeRectangle);
    chart->addSeries(targets);
    chart->addSeries(reached);
    auto* ax = new QValueAxis;
    ax->setTitleText(xName);
    auto* ay = new QValueAxis;
    ay->setTitleText(yName);
    chart->addAxis(ax, Qt::AlignBottom);
    chart->addAxis(ay, Qt::AlignLeft);
    for (QScatterSeries* s : {targets, reached}) {
        s->attachAxis(ax);
        s->attachAxis(ay);
    }
    series[size_t(first)] = targets;
    series[size_t(first + 1)] = reached;
    return chart;
}

} // namespace

CalibrationPanel::CalibrationPanel(device::RobotSession* session, const RobotProfile& profile, QString profilePath,
                                   QWidget* parent)
    : QWidget(parent), session_(session), profile_(profile), profilePath_(std::move(profilePath)) {
    buildUi();
    resetTargets();
    if (session_) {
        measurement_ = new device::MeasurementRun(session_, this);
        connect(measurement_, &device::MeasurementRun::sampled, this,
                [this](const AccuracySample& s, bool measured) { addResultRow(s, measured); });
        connect(measurement_, &device::MeasurementRun::moving, this,
                [this](int index, int total) { setStatus(tr("Moving to target %1 of %2").arg(index + 1).arg(total)); });
        connect(measurement_, &device::MeasurementRun::failed, this, [this](const QString& why) { failRun(why); });
        connect(measurement_, &device::MeasurementRun::finished, this, [this] {
            run_->setEnabled(true);
            setStatus(truth_ ? tr("Run finished; measured = the plant's true position.")
                             : tr("Run finished: enter the measured positions."));
            recompute();
            emit runFinished();
        });
    }
}

void CalibrationPanel::buildUi() {
    // Laid out for a bottom dock ~220 px tall: two rows of buttons (the run, the fit), then side by
    // side the targets, the results (measured, report, fitted parameters as tabs) and the plots.
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(4, 4, 4, 4);
    layout->setSpacing(4);

    layout->addLayout(buildRunRow());
    layout->addLayout(buildFitRow());
    buildTargetTable();
    QTabWidget* results = buildResults();
    QSplitter* plots = buildPlots();

    auto* split = new QSplitter(Qt::Horizontal);
    split->setChildrenCollapsible(false);
    split->addWidget(targetTable_);
    split->addWidget(results);
    split->addWidget(plots);
    split->setStretchFactor(0, 1);
    split->setStretchFactor(1, 2);
    split->setStretchFactor(2, 4);
    layout->addWidget(split, 1);
}

QHBoxLayout* CalibrationPanel::buildRunRow() {
    // Row 1: the targets and the run.
    auto* tb = new QHBoxLayout;
    tb->addWidget(new QLabel(tr("<b>Targets</b>")));
    auto* add = new QPushButton(tr("Add"));
    auto* remove = new QPushButton(tr("Remove"));
    auto* defaults = new QPushButton(tr("Thesis five"));
    auto* plan = new QPushButton(tr("Calibration plan (15)"));
    run_ = new QPushButton(tr("Run on robot"));
    run_->setEnabled(session_ != nullptr);
    for (QPushButton* b : {add, remove, defaults, plan, run_})
        tb->addWidget(b);
    status_ = new MessageLabel(1);
    status_->setObjectName(QStringLiteral("calibrationStatus"));
    tb->addWidget(status_, 1);

    connect(add, &QPushButton::clicked, this, [this] {
        const int r = targetTable_->rowCount();
        targetTable_->insertRow(r);
        for (int c = 0; c < 3; ++c)
            targetTable_->setItem(r, c, numberItem(c == 2 ? 100 : 0, 1, true));
    });
    connect(remove, &QPushButton::clicked, this, [this] {
        if (targetTable_->currentRow() >= 0)
            targetTable_->removeRow(targetTable_->currentRow());
    });
    connect(defaults, &QPushButton::clicked, this, &CalibrationPanel::resetTargets);
    connect(plan, &QPushButton::clicked, this, &CalibrationPanel::usePlan);
    connect(run_, &QPushButton::clicked, this, &CalibrationPanel::runTargets);

    return tb;
}

QHBoxLayout* CalibrationPanel::buildFitRow() {
    // Row 2: the fit.
    auto* kinds = new QHBoxLayout;
    kinds->addWidget(new QLabel(tr("<b>Fit</b>")));
    const char* names[] = {"column axes X, Y", "heights / endstops", "link lengths", "counts per mm"};
    for (size_t i = 0; i < kindBoxes_.size(); ++i) {
        kindBoxes_[i] = new QCheckBox(tr(names[i]));
        kindBoxes_[i]->setChecked(i < 3);
        kinds->addWidget(kindBoxes_[i]);
    }
    calibrate_ = new QPushButton(tr("Calibrate"));
    save_ = new QPushButton(tr("Save beside the profile"));
    save_->setEnabled(false);
    kinds->addWidget(calibrate_);
    kinds->addWidget(save_);
    kinds->addStretch();

    connect(calibrate_, &QPushButton::clicked, this, &CalibrationPanel::calibrateNow);
    connect(save_, &QPushButton::clicked, this, &CalibrationPanel::saveCalibrated);
    return kinds;
}

void CalibrationPanel::buildTargetTable() {
    targetTable_ = new QTableWidget(0, 3);
    targetTable_->setObjectName(QStringLiteral("calibrationTargets"));
    targetTable_->setHorizontalHeaderLabels({tr("X mm"), tr("Y mm"), tr("Z mm")});
    targetTable_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
    targetTable_->verticalHeader()->setDefaultSectionSize(22);
    targetTable_->setMinimumWidth(200);
}

QTabWidget* CalibrationPanel::buildResults() {
    // Results: set points, counts, measured (editable); the report (eq. 7.1 / 7.2); the fit.
    resultTable_ = new QTableWidget(0, kResultColumns);
    resultTable_->setObjectName(QStringLiteral("calibrationResults"));
    resultTable_->setHorizontalHeaderLabels({tr("target X"), tr("target Y"), tr("target Z"), tr("set A"), tr("set B"),
                                             tr("set C"), tr("count A"), tr("count B"), tr("count C"), tr("measured X"),
                                             tr("measured Y"), tr("measured Z")});
    resultTable_->verticalHeader()->setDefaultSectionSize(22);
    resultTable_->setToolTip(tr("Enter the measured positions in the last three columns"));
    connect(resultTable_, &QTableWidget::itemChanged, this, &CalibrationPanel::recompute);

    reportTable_ = new QTableWidget(0, 6);
    reportTable_->setHorizontalHeaderLabels(
        {tr("A err % (7.1)"), tr("B err %"), tr("C err %"), tr("Ex mm"), tr("Ey mm"), tr("Ez mm")});
    reportTable_->setEditTriggers(QAbstractItemView::NoEditTriggers);
    reportTable_->verticalHeader()->setDefaultSectionSize(22);
    reportLabel_ = new QLabel(tr("No report yet."));
    reportLabel_->setWordWrap(true);
    auto* reportPage = new QWidget;
    auto* rl = new QVBoxLayout(reportPage);
    rl->setContentsMargins(0, 0, 0, 0);
    rl->addWidget(reportLabel_);
    rl->addWidget(reportTable_, 1);

    fitLabel_ = new QLabel;
    fitLabel_->setWordWrap(true);
    parameterTable_ = new QTableWidget(0, 5);
    parameterTable_->setHorizontalHeaderLabels({tr("column"), tr("parameter"), tr("before"), tr("after"), tr("σ")});
    parameterTable_->setEditTriggers(QAbstractItemView::NoEditTriggers);
    parameterTable_->verticalHeader()->setDefaultSectionSize(22);
    auto* fitPage = new QWidget;
    auto* fl = new QVBoxLayout(fitPage);
    fl->setContentsMargins(0, 0, 0, 0);
    fl->addWidget(fitLabel_);
    fl->addWidget(parameterTable_, 1);

    auto* results = new QTabWidget;
    results->setObjectName(QStringLiteral("calibrationResultTabs"));
    results->setDocumentMode(true);
    results->addTab(resultTable_, tr("Reached and measured"));
    results->addTab(reportPage, tr("Report"));
    results->addTab(fitPage, tr("Fit"));
    // The answer in front: the report after a run, the fitted parameters after a fit.
    connect(this, &CalibrationPanel::runFinished, results,
            [results, reportPage] { results->setCurrentWidget(reportPage); });
    connect(this, &CalibrationPanel::calibrated, results,
            [results, fitPage](bool) { results->setCurrentWidget(fitPage); });

    return results;
}

QSplitter* CalibrationPanel::buildPlots() {
    xyChart_ = makeChart(tr("XY [mm]: ● target, ■ reached"), tr("X mm"), tr("Y mm"), series_, 0);
    xzChart_ = makeChart(tr("XZ [mm]: ● target, ■ reached"), tr("X mm"), tr("Z mm"), series_, 2);
    auto* plots = new QSplitter(Qt::Horizontal);
    plots->setChildrenCollapsible(false);
    for (QChart* c : {xyChart_, xzChart_}) {
        // Small plots: the legend's words go in the title, the axes carry only their numbers.
        c->setMargins(QMargins(2, 2, 2, 2));
        c->legend()->hide();
        for (QAbstractAxis* a : c->axes())
            a->setTitleVisible(false);
        auto* view = new QChartView(c);
        view->setRenderHint(QPainter::Antialiasing);
        view->setMinimumSize(200, 150);
        plots->addWidget(view);
    }

    return plots;
}

std::vector<Eigen::Vector3d> CalibrationPanel::targets() const {
    std::vector<Eigen::Vector3d> out;
    for (int r = 0; r < targetTable_->rowCount(); ++r) {
        const auto x = cellNumber(targetTable_, r, 0), y = cellNumber(targetTable_, r, 1),
                   z = cellNumber(targetTable_, r, 2);
        if (x && y && z)
            out.emplace_back(*x, *y, *z);
    }
    return out;
}

void CalibrationPanel::setTargets(const std::vector<Eigen::Vector3d>& targets) {
    targetTable_->setRowCount(0);
    for (const Eigen::Vector3d& p : targets) {
        const int r = targetTable_->rowCount();
        targetTable_->insertRow(r);
        for (int c = 0; c < 3; ++c)
            targetTable_->setItem(r, c, numberItem(p[c], 1, true));
    }
}

void CalibrationPanel::resetTargets() {
    setTargets(defaultAccuracyTargets());
}

void CalibrationPanel::usePlan() {
    setTargets(measurementPlan(profile_));
    setStatus(tr("%1 calibration points, spread over the workspace").arg(targetTable_->rowCount()));
}

void CalibrationPanel::setTrueGeometry(std::optional<RobotProfile> truth) {
    truth_ = std::move(truth);
}

void CalibrationPanel::setStatus(const QString& text) {
    status_->setMessage(text);
}
QString CalibrationPanel::statusText() const {
    return status_->message();
}

void CalibrationPanel::addResultRow(const AccuracySample& s, bool hasMeasured) {
    const QSignalBlocker block(resultTable_);
    const int r = resultTable_->rowCount();
    resultTable_->insertRow(r);
    for (int k = 0; k < 3; ++k)
        resultTable_->setItem(r, kTX + k, numberItem(s.target[k], 2, false));
    for (int c = 0; c < kColumnCount; ++c) {
        resultTable_->setItem(r, kSetA + c, numberItem(s.setPointCounts[c], 0, false));
        resultTable_->setItem(r, kCntA + c, numberItem(s.reachedCounts[c], 0, false));
    }
    for (int k = 0; k < 3; ++k)
        resultTable_->setItem(r, kMX + k, hasMeasured ? numberItem(s.measured[k], 3, true) : new QTableWidgetItem);
}

void CalibrationPanel::setResults(const std::vector<AccuracySample>& samples, const std::vector<bool>& hasMeasured) {
    {
        const QSignalBlocker block(resultTable_);
        resultTable_->setRowCount(0);
    }
    for (size_t i = 0; i < samples.size(); ++i)
        addResultRow(samples[i], i < hasMeasured.size() && hasMeasured[i]);
    recompute();
}

std::vector<AccuracySample> CalibrationPanel::samples() const {
    std::vector<AccuracySample> out;
    for (int r = 0; r < resultTable_->rowCount(); ++r) {
        AccuracySample s;
        bool ok = true;
        for (int k = 0; k < 3 && ok; ++k) {
            const auto t = cellNumber(resultTable_, r, kTX + k), m = cellNumber(resultTable_, r, kMX + k);
            ok = t && m;
            if (ok) {
                s.target[k] = *t;
                s.measured[k] = *m;
            }
        }
        for (int c = 0; c < kColumnCount && ok; ++c) {
            const auto set = cellNumber(resultTable_, r, kSetA + c), cnt = cellNumber(resultTable_, r, kCntA + c);
            ok = set && cnt;
            if (ok) {
                s.setPointCounts[c] = *set;
                s.reachedCounts[c] = *cnt;
            }
        }
        if (ok)
            out.push_back(s);
    }
    return out;
}

void CalibrationPanel::recompute() {
    const std::vector<AccuracySample> s = samples();
    reportTable_->setRowCount(0);
    if (s.empty()) {
        report_.reset();
        reportLabel_->setText(
            tr("Enter the measured positions (or run on the simulated robot with its true geometry)."));
        updatePlots(s);
        return;
    }
    report_ = accuracyReport(s);
    for (const AccuracyRow& row : report_->rows) {
        const int r = reportTable_->rowCount();
        reportTable_->insertRow(r);
        for (int c = 0; c < kColumnCount; ++c)
            reportTable_->setItem(r, c, numberItem(row.columnErrorPercent[c], 3, false));
        for (int k = 0; k < 3; ++k)
            reportTable_->setItem(r, 3 + k, numberItem(row.error[k], 3, false));
    }
    reportLabel_->setText(tr("Mean square (eq. 7.2) over %1 points: Sx %2, Sy %3, Sz %4 mm²; RMS %5 mm")
                              .arg(s.size())
                              .arg(report_->meanSquareMm2.x(), 0, 'f', 5)
                              .arg(report_->meanSquareMm2.y(), 0, 'f', 5)
                              .arg(report_->meanSquareMm2.z(), 0, 'f', 5)
                              .arg(report_->rmsMm, 0, 'f', 4));
    updatePlots(s);
}

void CalibrationPanel::updatePlots(const std::vector<AccuracySample>& s) {
    for (QScatterSeries* series : series_)
        series->clear();
    double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    bool first = true;
    for (const AccuracySample& a : s) {
        series_[0]->append(a.target.x(), a.target.y());
        series_[1]->append(a.measured.x(), a.measured.y());
        series_[2]->append(a.target.x(), a.target.z());
        series_[3]->append(a.measured.x(), a.measured.z());
        for (const Eigen::Vector3d& p : {a.target, a.measured})
            for (int k = 0; k < 3; ++k) {
                lo[k] = first ? p[k] : std::min(lo[k], p[k]);
                hi[k] = first ? p[k] : std::max(hi[k], p[k]);
                first = false;
            }
    }
    auto range = [&](QChart* chart, int kx, int ky) {
        const auto axesX = chart->axes(Qt::Horizontal), axesY = chart->axes(Qt::Vertical);
        if (!axesX.isEmpty())
            axesX.first()->setRange(lo[kx] - 10, hi[kx] + 10);
        if (!axesY.isEmpty())
            axesY.first()->setRange(lo[ky] - 10, hi[ky] + 10);
    };
    range(xyChart_, 0, 1);
    range(xzChart_, 0, 2);
}

// ---- a run on the robot: device::MeasurementRun, one target after another ----

void CalibrationPanel::runTargets() {
    if (!measurement_ || measurement_->running())
        return;
    const std::vector<Eigen::Vector3d> targets = this->targets();
    if (targets.empty()) {
        setStatus(tr("No targets to run."));
        return;
    }
    if (const device::Result r = device::MeasurementRun::checkTargets(profile_, targets); !r) {
        setStatus(tr("Not run: %1").arg(r.message()));
        return;
    }
    {
        const QSignalBlocker block(resultTable_);
        resultTable_->setRowCount(0);
    }
    run_->setEnabled(false);
    if (const device::Result r = measurement_->start(targets, kRunFeedMmPerS, truth_); !r)
        failRun(r.message());
}

void CalibrationPanel::failRun(const QString& why) {
    run_->setEnabled(session_ != nullptr);
    setStatus(
        tr("Run stopped after %1 of %2 targets: %3").arg(measurement_->done()).arg(measurement_->total()).arg(why));
    recompute();
}

// ---- calibration ----

void CalibrationPanel::setFitKinds(const std::array<bool, kCalibParamKinds>& fit) {
    kindBoxes_[0]->setChecked(fit[int(CalibParam::AxisX)] || fit[int(CalibParam::AxisY)]);
    kindBoxes_[1]->setChecked(fit[int(CalibParam::Height)]);
    kindBoxes_[2]->setChecked(fit[int(CalibParam::Link)]);
    kindBoxes_[3]->setChecked(fit[int(CalibParam::CountsPerMm)]);
}

std::array<bool, kCalibParamKinds> CalibrationPanel::fitKinds() const {
    std::array<bool, kCalibParamKinds> fit{};
    fit[int(CalibParam::AxisX)] = fit[int(CalibParam::AxisY)] = kindBoxes_[0]->isChecked();
    fit[int(CalibParam::Height)] = kindBoxes_[1]->isChecked();
    fit[int(CalibParam::Link)] = kindBoxes_[2]->isChecked();
    fit[int(CalibParam::CountsPerMm)] = kindBoxes_[3]->isChecked();
    return fit;
}

void CalibrationPanel::calibrateNow() {
    std::vector<CalibrationPoint> points;
    for (const AccuracySample& s : samples())
        points.push_back({s.reachedCounts, s.measured});
    CalibrationOptions options;
    options.fit = fitKinds();
    fit_ = calibrate(profile_, points, options);
    parameterTable_->setRowCount(0);
    for (const ParameterEstimate& e : fit_->parameters) {
        const int r = parameterTable_->rowCount();
        parameterTable_->insertRow(r);
        parameterTable_->setItem(r, 0, new QTableWidgetItem(QString::fromLatin1(kColumnNames[e.column])));
        parameterTable_->setItem(r, 1, new QTableWidgetItem(QString::fromLatin1(calibParamName(e.param))));
        parameterTable_->setItem(r, 2, numberItem(e.before, 4, false));
        parameterTable_->setItem(r, 3, numberItem(e.after, 4, false));
        parameterTable_->setItem(r, 4, numberItem(e.sigma, 4, false));
    }
    const QString rms = tr("%1 points: residual RMS %2 mm before, %3 mm after; condition %4")
                            .arg(points.size())
                            .arg(fit_->rmsBeforeMm, 0, 'f', 4)
                            .arg(fit_->rmsAfterMm, 0, 'f', 4)
                            .arg(fit_->condition, 0, 'g', 3);
    if (fit_->accepted)
        fitLabel_->setText(rms + tr(". Accepted."));
    else
        fitLabel_->setText(rms + tr(". Refused: %1").arg(QString::fromStdString(fit_->refusal)));
    save_->setEnabled(fit_->accepted && !profilePath_.isEmpty());
    emit calibrated(fit_->accepted);
}

bool CalibrationPanel::saveCalibrated() {
    if (!fit_ || !fit_->accepted) {
        setStatus(tr("Nothing to save: no accepted fit."));
        return false;
    }
    if (profilePath_.isEmpty()) {
        setStatus(tr("Nothing saved: the profile has no file to save beside."));
        return false;
    }
    const QString path = QString::fromStdString(calibratedProfilePath(profilePath_.toStdString()));
    if (const std::string e = saveProfileFile(fit_->profile, path.toStdString()); !e.empty()) {
        setStatus(tr("Not saved: %1").arg(QString::fromStdString(e)));
        return false;
    }
    setStatus(tr("Saved %1 (the original is unchanged).").arg(path));
    emit saved(path);
    return true;
}

} // namespace delta::ui
