// PidPanel: PID tuning per column — gains (apply, save), step tests plotted and overlaid with metrics, CSV/PNG export,
// relay autotune with suggested gains.
//
// The panel holds the runs it has shown (per column) and nothing of the machine's state: gains are
// what the backend last reported, records are what it sent. The backend is either the robot
// (through RobotSession) or the plant model (OfflinePidTuning).
#pragma once

#include "core/control/autotune.h"
#include "core/control/step_metrics.h"
#include "device/pid_tuning.h"

#include <QList>
#include <QPointF>
#include <QPointer>
#include <QWidget>

#include <array>
#include <optional>
#include <vector>

class QChart;
class QChartView;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineSeries;
class QPushButton;
class QSpinBox;
class QTabBar;
class QTabWidget;
class QTableWidget;
class QValueAxis;
class QVBoxLayout;

namespace delta::ui {

class MessageLabel;

class PidPanel : public QWidget {
    Q_OBJECT
public:
    explicit PidPanel(QWidget* parent = nullptr);

    // Adds a backend the user can choose (the panel does not own it); the first added is current.
    void addBackend(device::PidTuning* backend);
    void setCurrentBackend(int index);
    device::PidTuning* currentBackend() const;

    int column() const;
    void setColumn(int column);

    // A run shown in the plots: its column, gains and record, and its metrics.
    struct Run {
        int column = 0;
        delta::control::PidGains gains;
        delta::control::StepRecord record;
        std::optional<delta::control::StepMetrics> metrics;
        QString label;
    };
    const std::vector<Run>& runs() const { return runs_; }
    std::vector<const Run*> runsOfColumn(int column) const;

    // The suggestions of the last autotune of the current column (empty before one).
    struct Suggestion {
        delta::control::TuningRule rule;
        delta::control::PidGains gains;
    };
    const std::vector<Suggestion>& suggestions() const { return suggestions_; }
    std::optional<delta::control::RelayAnalysis> lastAutotune() const { return lastAutotune_; }
    std::size_t autotuneSampleCount() const { return tuneSamples_; }

    delta::control::PidGains editedGains() const;
    void setEditedGains(const delta::control::PidGains& gains);

    // The widgets a test or a tour drives.
    QPushButton* applyButton() const { return gains_.apply; }
    QPushButton* stepButton() const { return stepTest_.run; }
    QPushButton* autotuneButton() const { return tune_.run; }
    QSpinBox* stepSizeBox() const { return stepTest_.size; }         // counts
    QSpinBox* stepDurationBox() const { return stepTest_.duration; } // ms
    QComboBox* backendBox() const { return backendBox_; }
    QTableWidget* metricsTable() const { return metrics_; }
    QTableWidget* suggestionTable() const { return rules_; }
    QTabWidget* plotTabs() const { return plotTabs_; }
    QChart* responseChart() const { return posChart_; }
    QChart* controlChart() const { return ctlChart_; }
    QChart* autotuneChart() const { return tunePlot_.chart; }

    // CSV: one row per sample of every run of the current column. PNG: the two plots. Return an
    // error message, or empty on success.
    QString exportCsv(const QString& path) const;
    QString exportPng(const QString& path);

public slots:
    void applyGains();
    void saveGains();
    void runStep();
    void runAutotune();
    void clearRuns();
    void applySuggestion(int row);

signals:
    void runAdded(int index);
    void autotuneDone();
    void status(const QString& text);

private:
    // False (and a status message) while a gain box still shows "—" (not read from the backend).
    bool gainsKnown();
    void showGainsUnknown();
    QChartView* buildCharts(); // returns the autotune's view
    void buildPlotTabs(QChartView* tuneView);
    QWidget* buildControls();
    void buildGainRows(QVBoxLayout* v);
    void buildStepRows(QVBoxLayout* v);
    void buildTuneRows(QVBoxLayout* v);
    void connectControls();
    QWidget* buildRules();
    void connectBackend(device::PidTuning* backend);
    void onGains(int column, const delta::control::PidGains& gains);
    void onStep(int column, const delta::control::StepRecord& record);
    void onTuneSamples(int column, const std::vector<double>& t, const std::vector<double>& y);
    void onTuneFinished(int column, const delta::control::RelayAnalysis& a);
    void onFailed(const QString& reason);
    void rebuildPlots();
    void rebuildMetrics();
    void setBusy(bool busy);

    std::vector<QPointer<device::PidTuning>> backends_;
    int backendIndex_ = -1;
    std::vector<Run> runs_;
    std::vector<Suggestion> suggestions_;
    std::optional<delta::control::RelayAnalysis> lastAutotune_;
    std::size_t tuneSamples_ = 0;
    int runCounter_ = 0;
    // The gains a step was started with (the boxes may be edited while it runs): its run's label.
    std::optional<delta::control::PidGains> stepGains_;

    // The gains rows: Kp, Ki, Kd, apply, save.
    struct GainControls {
        QDoubleSpinBox* kp = nullptr;
        QDoubleSpinBox* ki = nullptr;
        QDoubleSpinBox* kd = nullptr;
        QPushButton* apply = nullptr;
        QPushButton* save = nullptr;
    };
    // The step test rows: step size, recorded time, run, clear, the exports.
    struct StepTestControls {
        QSpinBox* size = nullptr;
        QSpinBox* duration = nullptr;
        QPushButton* run = nullptr;
        QPushButton* clear = nullptr;
        QPushButton* csv = nullptr;
        QPushButton* png = nullptr;
    };
    // The autotune rows: relay amplitude h, hysteresis, cycles, start, the result.
    struct TuneControls {
        QSpinBox* relayAmplitude = nullptr;
        QSpinBox* hysteresis = nullptr;
        QSpinBox* cycles = nullptr;
        QPushButton* run = nullptr;
        MessageLabel* result = nullptr;
    };
    // The autotune plot: the samples so far, the axes following their range.
    struct TunePlot {
        QChart* chart = nullptr;
        QLineSeries* series = nullptr;
        QList<QPointF> points; // what `series` shows
        QValueAxis* x = nullptr;
        QValueAxis* y = nullptr;
        double min = 0, max = 0;
    };

    QTabBar* columns_ = nullptr;
    QComboBox* backendBox_ = nullptr;
    GainControls gains_;
    StepTestControls stepTest_;
    TuneControls tune_;
    QTableWidget* rules_ = nullptr;
    QTableWidget* metrics_ = nullptr;
    MessageLabel* statusLabel_ = nullptr;
    QTabWidget* plotTabs_ = nullptr;
    QChartView* posView_ = nullptr;
    QChartView* ctlView_ = nullptr;
    QChart* posChart_ = nullptr;
    QChart* ctlChart_ = nullptr;
    TunePlot tunePlot_;
};

} // namespace delta::ui
