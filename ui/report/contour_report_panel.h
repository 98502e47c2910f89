// ContourReportPanel: the contour report of the last traced job (core/analysis/contour_error) — its figures (RMS,
// p95, max while drawing and over all moves, corner overshoot, corners cut, job time, samples lost), the worst
// places and the corners cut with their source lines (a click names the line: lineActivated), and the error along
// the path as a plot. It only displays what it is given; the trace and the report come from device/ and core/.
#pragma once

#include "core/analysis/contour_error.h"

#include <QString>
#include <QStringList>
#include <QWidget>

class QCheckBox;
class QLabel;
class QTreeWidget;
class QTreeWidgetItem;

class QChartView;
class QLineSeries;

namespace delta::ui {

class ContourReportPanel : public QWidget {
    Q_OBJECT
public:
    explicit ContourReportPanel(QWidget* parent = nullptr);

    // Whether jobs are traced (the checkbox); available: the firmware offers a trace (else unchecked and disabled,
    // with why).
    bool traceWanted() const;
    void setTraceAvailable(bool available, const QString& why = {});

    // The report of a job's trace: `samples` the trace it judged (their times for the plot), `sourceLines` the job's
    // text by line (for the worst places' text), `trace` a line about the trace itself (samples, lost ones).
    void setReport(const ContourReport& report, const std::vector<TraceSample>& samples, const QStringList& sourceLines,
                   const QString& trace);
    // No report (a message instead: why there is none, or "recording...").
    void setMessage(const QString& text);

    // For tests: the figures as shown, and the list of places.
    QString figuresText() const;
    QTreeWidget* places() const { return places_; }
    int plotPoints() const;

signals:
    void lineActivated(int line);

private:
    void placeClicked(QTreeWidgetItem* item);

    QCheckBox* traceJobs_ = nullptr;
    QLabel* figures_ = nullptr;
    QTreeWidget* places_ = nullptr;
    QChartView* chart_ = nullptr;
    QLineSeries* series_ = nullptr;
};

} // namespace delta::ui
