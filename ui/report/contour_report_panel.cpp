// The contour report of the last traced job: figures, worst places, corners cut, the error along the path
// (contour_report_panel.h).
#include "ui/report/contour_report_panel.h"

#include "core/base/number_format.h"

#include <QCheckBox>
#include <QHeaderView>
#include <QLabel>
#include <QSplitter>
#include <QTreeWidget>
#include <QVBoxLayout>
#include <QtCharts/QChart>
#include <QtCharts/QChartView>
#include <QtCharts/QLineSeries>
#include <QtCharts/QValueAxis>

#include <algorithm>

namespace delta::ui {

namespace {

QString mm(double v) {
    return QString::fromStdString(formatNumber(v, 4));
}

QString figures(const std::optional<ContourFigures>& f) {
    if (!f)
        return ContourReportPanel::tr("unknown (no sample near a drawing move)");
    return ContourReportPanel::tr("RMS %1 mm, p95 %2 mm, max %3 mm").arg(mm(f->rmsMm), mm(f->p95Mm), mm(f->maxMm));
}

QString point(const Eigen::Vector3d& p) {
    return QStringLiteral("(%1, %2, %3)")
        .arg(QString::fromStdString(formatNumber(p.x(), 2)), QString::fromStdString(formatNumber(p.y(), 2)),
             QString::fromStdString(formatNumber(p.z(), 2)));
}

QString lineText(const QStringList& lines, std::uint32_t line) {
    return line >= 1 && line <= std::uint32_t(lines.size()) ? lines[int(line - 1)].trimmed() : QString();
}

} // namespace

ContourReportPanel::ContourReportPanel(QWidget* parent) : QWidget(parent) {
    traceJobs_ = new QCheckBox(tr("Trace each job (the measured path, 100 samples/s)"));
    traceJobs_->setObjectName(QStringLiteral("traceJobs"));
    traceJobs_->setChecked(true);
    figures_ = new QLabel;
    figures_->setObjectName(QStringLiteral("contourFigures"));
    figures_->setWordWrap(true);
    figures_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    places_ = new QTreeWidget;
    places_->setObjectName(QStringLiteral("contourPlaces"));
    places_->setColumnCount(4);
    places_->setHeaderLabels({tr("Line"), tr("Error"), tr("Where"), tr("G-code")});
    places_->setRootIsDecorated(false);
    places_->header()->setSectionResizeMode(QHeaderView::ResizeToContents);
    places_->setToolTip(tr("Click a place to show its line in the G-code editor"));
    connect(places_, &QTreeWidget::itemClicked, this, [this](QTreeWidgetItem* item) { placeClicked(item); });
    connect(places_, &QTreeWidget::itemActivated, this, [this](QTreeWidgetItem* item) { placeClicked(item); });

    series_ = new QLineSeries;
    auto* chart = new QChart;
    chart->addSeries(series_);
    chart->legend()->hide();
    chart->setTitle(tr("Contour error along the path"));
    auto* x = new QValueAxis;
    x->setTitleText(tr("time [s]"));
    auto* y = new QValueAxis;
    y->setTitleText(tr("error [mm]"));
    chart->addAxis(x, Qt::AlignBottom);
    chart->addAxis(y, Qt::AlignLeft);
    series_->attachAxis(x);
    series_->attachAxis(y);
    chart_ = new QChartView(chart);
    chart_->setMinimumHeight(160);

    auto* split = new QSplitter(Qt::Vertical);
    split->addWidget(places_);
    split->addWidget(chart_);
    auto* layout = new QVBoxLayout(this);
    layout->addWidget(traceJobs_);
    layout->addWidget(figures_);
    layout->addWidget(split, 1);
    setMessage(tr("No traced job yet: run a job with the trace on."));
}

bool ContourReportPanel::traceWanted() const {
    return traceJobs_->isEnabled() && traceJobs_->isChecked();
}

void ContourReportPanel::setTraceAvailable(bool available, const QString& why) {
    traceJobs_->setEnabled(available);
    traceJobs_->setToolTip(available ? QString() : why);
}

void ContourReportPanel::setMessage(const QString& text) {
    figures_->setText(text);
    places_->clear();
    series_->clear();
}

void ContourReportPanel::setReport(const ContourReport& r, const std::vector<TraceSample>& samples,
                                   const QStringList& sourceLines, const QString& trace) {
    QString t = tr("<b>While drawing:</b> %1<br><b>All moves:</b> %2<br>").arg(figures(r.drawing), figures(r.all));
    t += r.maxOvershootMm ? tr("<b>Corner overshoot:</b> %1 mm at most over %2 corners<br>")
                                .arg(mm(*r.maxOvershootMm))
                                .arg(r.corners.size())
                          : tr("<b>Corner overshoot:</b> no corner<br>");
    t += tr("<b>Corners cut</b> (never reached within 0.1 mm): %1<br>").arg(r.missed.size());
    t += tr("<b>Job time:</b> %1 s; %2").arg(QString::fromStdString(formatNumber(r.jobS, 2)), trace.toHtmlEscaped());
    figures_->setText(t);

    places_->clear();
    for (const ContourPlace& w : r.worst) {
        auto* item = new QTreeWidgetItem(
            places_, {QString::number(w.line), tr("%1 mm").arg(mm(w.distanceMm)),
                      tr("%1 s %2").arg(QString::fromStdString(formatNumber(w.tS, 2)), point(w.posMm)),
                      lineText(sourceLines, w.line)});
        item->setData(0, Qt::UserRole, int(w.line));
    }
    for (const MissedPoint& m : r.missed) {
        auto* item =
            new QTreeWidgetItem(places_, {QString::number(m.line),
                                          m.closestMm ? tr("cut: %1 mm").arg(mm(*m.closestMm)) : tr("cut: never near"),
                                          point(m.atMm), lineText(sourceLines, m.line)});
        item->setData(0, Qt::UserRole, int(m.line));
    }

    QList<QPointF> pts;
    pts.reserve(qsizetype(r.samples.size()));
    // One distance per sample, in the trace's order, against the time since its first sample.
    double top = 0;
    for (std::size_t i = 0; i < r.samples.size() && i < samples.size(); ++i) {
        pts.append(QPointF(samples[i].tS - samples.front().tS, r.samples[i].distanceMm));
        top = std::max(top, r.samples[i].distanceMm);
    }
    series_->replace(pts);
    const auto axes = chart_->chart()->axes();
    for (QAbstractAxis* a : axes) {
        if (a->orientation() == Qt::Horizontal)
            a->setRange(0, std::max(r.jobS, 1e-3));
        else
            a->setRange(0, std::max(top * 1.1, 1e-3));
    }
}

QString ContourReportPanel::figuresText() const {
    return figures_->text();
}

int ContourReportPanel::plotPoints() const {
    return int(series_->count());
}

void ContourReportPanel::placeClicked(QTreeWidgetItem* item) {
    const int line = item ? item->data(0, Qt::UserRole).toInt() : 0;
    if (line > 0)
        emit lineActivated(line);
}

} // namespace delta::ui
