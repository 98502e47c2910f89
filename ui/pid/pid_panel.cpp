// PidPanel: gains, step tests with overlaid plots and metrics, CSV/PNG export, relay autotune with rule suggestions.
#include "ui/pid/pid_panel.h"

#include "ui/common/message_label.h"
#include "ui/common/save_file_dialog.h"

#include <QChart>
#include <QChartView>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFile>
#include <QFileDialog>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLegendMarker>
#include <QLineSeries>
#include <QPainter>
#include <QPushButton>
#include <QScrollArea>
#include <QScrollBar>
#include <QSpinBox>
#include <QSplitter>
#include <QTabBar>
#include <QTabWidget>
#include <QTableWidget>
#include <QTextStream>
#include <QVBoxLayout>
#include <QValueAxis>

#include <algorithm>
#include <cmath>

namespace delta::ui {

using device::PidTuning;

namespace {

// Colours of successive runs (Okabe–Ito, readable by colour-blind users).
const QColor kRunColors[] = {QColor(0, 114, 178), QColor(213, 94, 0),   QColor(0, 158, 115), QColor(204, 121, 167),
                             QColor(230, 159, 0), QColor(86, 180, 233), QColor(0, 0, 0)};

QString gainsText(const delta::control::PidGains& g) {
    return QStringLiteral("Kp %1 Ki %2 Kd %3").arg(g.kp, 0, 'g', 4).arg(g.ki, 0, 'g', 4).arg(g.kd, 0, 'g', 4);
}

// Gains are 0..10000; the value just below (kGainUnknown, shown as "—") means not read yet.
constexpr double kGainUnknown = -1;

QDoubleSpinBox* gainBox() {
    auto* b = new QDoubleSpinBox;
    b->setDecimals(5);
    b->setRange(kGainUnknown, 10000);
    b->setSpecialValueText(QStringLiteral("—"));
    b->setValue(kGainUnknown);
    b->setSingleStep(0.01);
    b->setAccelerated(true);
    b->setMaximumWidth(100); // room for 12.34567; the range's 10000.00000 would make it ~130
    return b;
}

QChart* makeChart(const QString& title, const QString& xTitle, const QString& yTitle) {
    auto* chart = new QChart;
    chart->setTitle(title);
    chart->legend()->setAlignment(Qt::AlignBottom);
    chart->setMargins(QMargins(4, 4, 4, 4));
    auto* x = new QValueAxis;
    x->setTitleText(xTitle);
    x->setLabelFormat(QStringLiteral("%.2f"));
    auto* y = new QValueAxis;
    y->setTitleText(yTitle);
    y->setLabelFormat(QStringLiteral("%.0f")); // counts: absolute encoder counts run to five digits
    chart->addAxis(x, Qt::AlignBottom);
    chart->addAxis(y, Qt::AlignLeft);
    return chart;
}

QValueAxis* axisX(QChart* c) {
    return qobject_cast<QValueAxis*>(c->axes(Qt::Horizontal).value(0));
}
QValueAxis* axisY(QChart* c, int i = 0) {
    return qobject_cast<QValueAxis*>(c->axes(Qt::Vertical).value(i));
}

QLineSeries* addSeries(QChart* chart, const QString& name, const QColor& color, Qt::PenStyle style, double width,
                       const std::vector<QPointF>& points, QValueAxis* y) {
    auto* s = new QLineSeries;
    s->setName(name);
    QPen pen(color);
    pen.setStyle(style);
    pen.setWidthF(width);
    s->setPen(pen);
    s->replace(QList<QPointF>(points.begin(), points.end()));
    chart->addSeries(s);
    s->attachAxis(axisX(chart));
    s->attachAxis(y);
    return s;
}

// The rows of the controls column: a row added to `v`, a bold heading, a box with its label.
QHBoxLayout* addRow(QVBoxLayout* v) {
    auto* h = new QHBoxLayout;
    h->setSpacing(4);
    v->addLayout(h);
    return h;
}

QLabel* heading(const QString& text) {
    auto* l = new QLabel(text);
    QFont f = l->font();
    f.setBold(true);
    l->setFont(f);
    l->setMinimumWidth(64);
    return l;
}

void addLabelled(QHBoxLayout* h, const QString& text, QWidget* box, const QString& tip) {
    auto* l = new QLabel(text);
    l->setBuddy(box);
    l->setToolTip(tip);
    box->setToolTip(tip);
    h->addWidget(l);
    h->addWidget(box);
}

QString fmt(const std::optional<double>& v, int decimals) {
    return v ? QString::number(*v, 'f', decimals) : QStringLiteral("—");
}

} // namespace

PidPanel::PidPanel(QWidget* parent) : QWidget(parent) {
    qRegisterMetaType<delta::control::PidGains>();
    qRegisterMetaType<delta::control::StepRecord>();
    qRegisterMetaType<delta::control::RelayAnalysis>();

    buildPlotTabs(buildCharts());

    auto* controls = new QScrollArea;
    controls->setObjectName(QStringLiteral("pidControls"));
    controls->setWidget(buildControls());
    controls->setWidgetResizable(true);
    controls->setFrameShape(QFrame::NoFrame);
    controls->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    controls->setMinimumWidth(controls->widget()->sizeHint().width() +
                              controls->verticalScrollBar()->sizeHint().width());
    controls->setSizePolicy(QSizePolicy::Fixed, QSizePolicy::Preferred);

    auto* layout = new QHBoxLayout(this);
    layout->setContentsMargins(4, 4, 4, 4);
    layout->addWidget(controls);
    layout->addWidget(plotTabs_, 1);

    connect(columns_, &QTabBar::currentChanged, this, [this](int) {
        suggestions_.clear();
        lastAutotune_.reset();
        rules_->setRowCount(0);
        tune_.result->setMessage(QString());
        showGainsUnknown();
        if (PidTuning* b = currentBackend())
            b->requestGains(column());
        rebuildPlots();
        rebuildMetrics();
    });
    connect(backendBox_, &QComboBox::currentIndexChanged, this, &PidPanel::setCurrentBackend);
    connect(this, &PidPanel::status, statusLabel_, &MessageLabel::setMessage);
}

QChartView* PidPanel::buildCharts() {
    posChart_ = makeChart(tr("Step response"), tr("time [s]"), tr("counts"));
    ctlChart_ = makeChart(tr("Error and controller output"), tr("time [s]"), tr("error [counts]"));
    {
        auto* out = new QValueAxis;
        out->setTitleText(tr("output [PWM]"));
        out->setLabelFormat(QStringLiteral("%.0f"));
        ctlChart_->addAxis(out, Qt::AlignRight);
    }
    tunePlot_.chart = makeChart(tr("Relay autotune"), tr("time [s]"), tr("position [counts]"));
    tunePlot_.chart->legend()->hide();
    tunePlot_.series = new QLineSeries;
    tunePlot_.series->setPen(QPen(kRunColors[1], 1.2));
    tunePlot_.chart->addSeries(tunePlot_.series);
    tunePlot_.x = axisX(tunePlot_.chart);
    tunePlot_.y = axisY(tunePlot_.chart);
    tunePlot_.series->attachAxis(tunePlot_.x);
    tunePlot_.series->attachAxis(tunePlot_.y);

    posView_ = new QChartView(posChart_);
    ctlView_ = new QChartView(ctlChart_);
    auto* tuneView = new QChartView(tunePlot_.chart);
    for (QChartView* v : {posView_, ctlView_, tuneView}) {
        v->setRenderHint(QPainter::Antialiasing);
        v->setMinimumSize(200, 160); // below this Qt Charts elides the axis labels to "…"
    }
    return tuneView;
}

void PidPanel::buildPlotTabs(QChartView* tuneView) {
    metrics_ = new QTableWidget(0, 7);
    metrics_->setHorizontalHeaderLabels({tr("run"), tr("gains"), tr("rise [s]"), tr("overshoot [%]"),
                                         tr("settling 2 % [s]"), tr("ss error [counts]"), tr("IAE [counts·s]")});
    metrics_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
    metrics_->horizontalHeader()->setStretchLastSection(true);
    metrics_->verticalHeader()->hide();
    metrics_->setEditTriggers(QAbstractItemView::NoEditTriggers);
    metrics_->setMinimumHeight(80); // header and two runs

    // The plots beside the controls, one at a time at the dock's full height: the step response,
    // the error and output, the runs' metrics, the relay autotune with its rules.
    auto* tunePage = new QSplitter(Qt::Horizontal);
    tunePage->setChildrenCollapsible(false);
    tunePage->addWidget(tuneView);
    tunePage->addWidget(buildRules());
    tunePage->setStretchFactor(0, 3);
    tunePage->setStretchFactor(1, 2);
    plotTabs_ = new QTabWidget;
    plotTabs_->setObjectName(QStringLiteral("pidPlotTabs"));
    plotTabs_->setDocumentMode(true);
    plotTabs_->addTab(posView_, tr("Step response"));
    plotTabs_->addTab(ctlView_, tr("Error and output"));
    plotTabs_->addTab(metrics_, tr("Runs"));
    plotTabs_->addTab(tunePage, tr("Relay autotune"));
}

QWidget* PidPanel::buildControls() {
    // A compact column: one row per task, so every box and button shows in a dock ~250 px tall.
    auto* w = new QWidget;
    auto* v = new QVBoxLayout(w);
    v->setContentsMargins(0, 0, 6, 0);
    v->setSpacing(3);
    columns_ = new QTabBar;
    columns_->setDrawBase(false);
    for (const char* name : {"A", "B", "C"})
        columns_->addTab(tr("Column %1").arg(QLatin1String(name)));
    backendBox_ = new QComboBox;
    QHBoxLayout* top = addRow(v);
    top->addWidget(columns_);
    top->addStretch();

    buildGainRows(v);
    buildStepRows(v);
    buildTuneRows(v);
    statusLabel_ = new MessageLabel(1);
    statusLabel_->setObjectName(QStringLiteral("pidStatus"));
    v->addWidget(statusLabel_);
    v->addStretch();

    connectControls();
    return w;
}

void PidPanel::buildGainRows(QVBoxLayout* v) {
    gains_.kp = gainBox();
    gains_.ki = gainBox();
    gains_.kd = gainBox();
    gains_.apply = new QPushButton(tr("Apply"));
    gains_.save = new QPushButton(tr("Save to EEPROM"));
    QHBoxLayout* gains = addRow(v);
    gains->addWidget(heading(tr("Gains")));
    addLabelled(gains, tr("Kp"), gains_.kp, tr("Kp [PWM/count]"));
    addLabelled(gains, tr("Ki"), gains_.ki, tr("Ki [PWM/(count·s)]"));
    addLabelled(gains, tr("Kd"), gains_.kd, tr("Kd [PWM/(count/s)]"));
    gains->addStretch();
    QHBoxLayout* gainButtons = addRow(v);
    gainButtons->addSpacing(68);
    gainButtons->addWidget(gains_.apply);
    gainButtons->addWidget(gains_.save);
    gainButtons->addStretch();
    gainButtons->addWidget(new QLabel(tr("Target:")));
    gainButtons->addWidget(backendBox_);
}

void PidPanel::buildStepRows(QVBoxLayout* v) {
    stepTest_.size = new QSpinBox;
    stepTest_.size->setRange(-20000, 20000);
    stepTest_.size->setValue(600);
    stepTest_.size->setSuffix(tr(" counts"));
    stepTest_.duration = new QSpinBox;
    stepTest_.duration->setRange(50, 10000);
    stepTest_.duration->setValue(3000);
    stepTest_.duration->setSuffix(tr(" ms"));
    stepTest_.run = new QPushButton(tr("Run step"));
    stepTest_.clear = new QPushButton(tr("Clear runs"));
    stepTest_.csv = new QPushButton(tr("Export CSV…"));
    stepTest_.png = new QPushButton(tr("Export PNG…"));
    QHBoxLayout* stepRow = addRow(v);
    stepRow->addWidget(heading(tr("Step test")));
    addLabelled(stepRow, tr("size"), stepTest_.size, tr("Set point step [counts]"));
    addLabelled(stepRow, tr("record"), stepTest_.duration, tr("Recorded time at the control rate [ms]"));
    stepRow->addStretch();
    QHBoxLayout* stepButtons = addRow(v);
    stepButtons->addSpacing(68);
    for (QPushButton* b : {stepTest_.run, stepTest_.clear, stepTest_.csv, stepTest_.png})
        stepButtons->addWidget(b);
    stepButtons->addStretch();
}

void PidPanel::buildTuneRows(QVBoxLayout* v) {
    tune_.relayAmplitude = new QSpinBox;
    tune_.relayAmplitude->setRange(10, 255);
    tune_.relayAmplitude->setValue(150);
    tune_.relayAmplitude->setSuffix(tr(" PWM"));
    tune_.hysteresis = new QSpinBox;
    tune_.hysteresis->setRange(0, 500);
    tune_.hysteresis->setSuffix(tr(" counts"));
    tune_.hysteresis->setValue(5); // above the encoder quantisation: see docs/performance.md, "PID"
    tune_.cycles = new QSpinBox;
    tune_.cycles->setRange(3, 50);
    tune_.cycles->setValue(8);
    tune_.run = new QPushButton(tr("Autotune"));
    QHBoxLayout* tuneRow = addRow(v);
    tuneRow->addWidget(heading(tr("Autotune")));
    addLabelled(tuneRow, tr("relay h"), tune_.relayAmplitude, tr("Relay output amplitude h [PWM] (Åström–Hägglund)"));
    addLabelled(tuneRow, tr("hyst."), tune_.hysteresis, tr("Relay hysteresis [counts]"));
    addLabelled(tuneRow, tr("cycles"), tune_.cycles, tr("Oscillation cycles to record"));
    tuneRow->addStretch();
    tune_.result = new MessageLabel(1);
    tune_.result->setObjectName(QStringLiteral("pidTuneResult"));
    QHBoxLayout* tuneButtons = addRow(v);
    tuneButtons->addSpacing(68);
    tuneButtons->addWidget(tune_.run);
    tuneButtons->addWidget(tune_.result, 1);
}

void PidPanel::connectControls() {
    connect(gains_.apply, &QPushButton::clicked, this, &PidPanel::applyGains);
    connect(gains_.save, &QPushButton::clicked, this, &PidPanel::saveGains);
    connect(stepTest_.run, &QPushButton::clicked, this, &PidPanel::runStep);
    connect(stepTest_.clear, &QPushButton::clicked, this, &PidPanel::clearRuns);
    connect(tune_.run, &QPushButton::clicked, this, &PidPanel::runAutotune);
    connect(stepTest_.csv, &QPushButton::clicked, this, [this] {
        const QString path = saveFileName(this, tr("Export runs as CSV"), QString(), tr("CSV (*.csv)"));
        if (!path.isEmpty()) {
            const QString err = exportCsv(path);
            emit status(err.isEmpty() ? tr("Saved %1").arg(path) : err);
        }
    });
    connect(stepTest_.png, &QPushButton::clicked, this, [this] {
        const QString path = saveFileName(this, tr("Export plots as PNG"), QString(), tr("PNG (*.png)"));
        if (!path.isEmpty()) {
            const QString err = exportPng(path);
            emit status(err.isEmpty() ? tr("Saved %1").arg(path) : err);
        }
    });
}

QWidget* PidPanel::buildRules() {
    // The autotune's suggestions: a click on a rule (its row or its Apply button) applies it.
    rules_ = new QTableWidget(0, 5);
    rules_->setObjectName(QStringLiteral("pidRules"));
    rules_->setHorizontalHeaderLabels({tr("rule"), tr("Kp"), tr("Ki"), tr("Kd"), QString()});
    rules_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
    rules_->horizontalHeader()->setSectionResizeMode(0, QHeaderView::Stretch);
    rules_->horizontalHeader()->setMinimumSectionSize(40);
    rules_->horizontalHeader()->setSectionResizeMode(4, QHeaderView::Fixed);
    rules_->horizontalHeader()->resizeSection(4, QPushButton(tr("Apply")).sizeHint().width());
    rules_->verticalHeader()->hide();
    rules_->setEditTriggers(QAbstractItemView::NoEditTriggers);
    rules_->setSelectionBehavior(QAbstractItemView::SelectRows);
    rules_->setSelectionMode(QAbstractItemView::SingleSelection);
    rules_->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    rules_->setToolTip(tr("Click a rule to apply its gains"));
    rules_->setMinimumWidth(300); // rule, Kp, Ki, Kd and the Apply button without scrolling
    connect(rules_, &QTableWidget::cellClicked, this, [this](int row, int) { applySuggestion(row); });
    return rules_;
}

void PidPanel::addBackend(PidTuning* backend) {
    backends_.emplace_back(backend);
    connectBackend(backend);
    backendBox_->addItem(backend->name());
    if (backendIndex_ < 0)
        setCurrentBackend(0);
}

void PidPanel::setCurrentBackend(int index) {
    if (index < 0 || index >= int(backends_.size()))
        return;
    backendIndex_ = index;
    if (backendBox_->currentIndex() != index)
        backendBox_->setCurrentIndex(index);
    if (PidTuning* b = currentBackend()) {
        gains_.save->setEnabled(b->canSave());
        showGainsUnknown();
        b->requestGains(column());
    }
}

PidTuning* PidPanel::currentBackend() const {
    return backendIndex_ >= 0 && backendIndex_ < int(backends_.size()) ? backends_[std::size_t(backendIndex_)].data()
                                                                       : nullptr;
}

void PidPanel::connectBackend(PidTuning* b) {
    // Only the current backend's answers are shown.
    auto current = [this, b] { return b == currentBackend(); };
    connect(b, &PidTuning::gainsReported, this, [this, current](int c, const delta::control::PidGains& g) {
        if (current())
            onGains(c, g);
    });
    connect(b, &PidTuning::stepFinished, this, [this, current](int c, const delta::control::StepRecord& r) {
        if (current())
            onStep(c, r);
    });
    connect(b, &PidTuning::autotuneSamples, this,
            [this, current](int c, const std::vector<double>& t, const std::vector<double>& y) {
                if (current())
                    onTuneSamples(c, t, y);
            });
    connect(b, &PidTuning::autotuneFinished, this, [this, current](int c, const delta::control::RelayAnalysis& a) {
        if (current())
            onTuneFinished(c, a);
    });
    connect(b, &PidTuning::failed, this, [this, current](const QString& why) {
        if (current())
            onFailed(why);
    });
    connect(b, &PidTuning::message, this, [this, current](const QString& text) {
        if (current())
            emit status(text);
    });
}

int PidPanel::column() const {
    return columns_->currentIndex();
}
void PidPanel::setColumn(int column) {
    columns_->setCurrentIndex(std::clamp(column, 0, 2));
}

delta::control::PidGains PidPanel::editedGains() const {
    return {gains_.kp->value(), gains_.ki->value(), gains_.kd->value()};
}

void PidPanel::setEditedGains(const delta::control::PidGains& g) {
    gains_.kp->setValue(g.kp);
    gains_.ki->setValue(g.ki);
    gains_.kd->setValue(g.kd);
}

std::vector<const PidPanel::Run*> PidPanel::runsOfColumn(int c) const {
    std::vector<const Run*> out;
    for (const Run& r : runs_)
        if (r.column == c)
            out.push_back(&r);
    return out;
}

bool PidPanel::gainsKnown() {
    const delta::control::PidGains g = editedGains();
    if (g.kp >= 0 && g.ki >= 0 && g.kd >= 0)
        return true;
    emit status(tr("The gains of column %1 have not been read yet (shown as —): wait for them or type all three.")
                    .arg(QLatin1Char(char('A' + column()))));
    return false;
}

void PidPanel::showGainsUnknown() {
    for (QDoubleSpinBox* b : {gains_.kp, gains_.ki, gains_.kd})
        b->setValue(kGainUnknown);
}

void PidPanel::applyGains() {
    if (!gainsKnown())
        return;
    if (PidTuning* b = currentBackend())
        b->applyGains(column(), editedGains());
}

void PidPanel::saveGains() {
    if (PidTuning* b = currentBackend())
        b->saveGains();
}

void PidPanel::runStep() {
    PidTuning* b = currentBackend();
    if (!b || !gainsKnown())
        return;
    // The step runs with the gains in the boxes: apply them first.
    b->applyGains(column(), editedGains());
    stepGains_ = editedGains();
    setBusy(true);
    plotTabs_->setCurrentIndex(0);
    emit status(tr("Step test on column %1 (%2)…").arg(QChar('A' + column())).arg(b->name()));
    b->runStep(column(), stepTest_.size->value(), stepTest_.duration->value() / 1000.0);
}

void PidPanel::runAutotune() {
    PidTuning* b = currentBackend();
    if (!b)
        return;
    tunePlot_.series->clear();
    tunePlot_.points.clear();
    tuneSamples_ = 0;
    tunePlot_.min = 1e300;
    tunePlot_.max = -1e300;
    suggestions_.clear();
    lastAutotune_.reset();
    rules_->setRowCount(0);
    tune_.result->setMessage(tr("Running…"));
    plotTabs_->setCurrentIndex(3);
    setBusy(true);
    b->runAutotune(column(),
                   {double(tune_.relayAmplitude->value()), double(tune_.hysteresis->value()), tune_.cycles->value()});
}

void PidPanel::clearRuns() {
    const int c = column();
    runs_.erase(std::remove_if(runs_.begin(), runs_.end(), [c](const Run& r) { return r.column == c; }), runs_.end());
    rebuildPlots();
    rebuildMetrics();
}

void PidPanel::applySuggestion(int row) {
    if (row < 0 || row >= int(suggestions_.size()))
        return;
    setEditedGains(suggestions_[std::size_t(row)].gains);
    applyGains();
    emit status(tr("Applied the %1 gains to column %2.")
                    .arg(QString::fromUtf8(delta::control::tuningRuleName(suggestions_[std::size_t(row)].rule)))
                    .arg(QChar('A' + column())));
}

void PidPanel::onGains(int c, const delta::control::PidGains& g) {
    if (c == column())
        setEditedGains(g);
}

void PidPanel::onStep(int c, const delta::control::StepRecord& record) {
    setBusy(false);
    Run run;
    run.column = c;
    run.gains = stepGains_.value_or(editedGains());
    stepGains_.reset();
    run.record = record;
    std::string why;
    run.metrics = delta::control::stepMetrics(record, &why);
    run.label = tr("run %1: %2").arg(++runCounter_).arg(gainsText(run.gains));
    runs_.push_back(std::move(run));
    if (c != column())
        setColumn(c);
    rebuildPlots();
    rebuildMetrics();
    emit status(why.empty() ? tr("Step test done.")
                            : tr("Step test done; metrics: %1").arg(QString::fromStdString(why)));
    emit runAdded(int(runs_.size()) - 1);
}

void PidPanel::onTuneSamples(int c, const std::vector<double>& t, const std::vector<double>& y) {
    if (c != column())
        return;
    tunePlot_.points.reserve(tunePlot_.points.size() + qsizetype(t.size()));
    for (std::size_t i = 0; i < t.size(); ++i) {
        tunePlot_.points.append(QPointF(t[i], y[i]));
        tunePlot_.min = std::min(tunePlot_.min, y[i]);
        tunePlot_.max = std::max(tunePlot_.max, y[i]);
    }
    // One replace per batch: QXYSeries::append(list) signals and redraws point by point, which
    // made the live plot crawl (seconds per batch) once it held a few thousand points.
    tunePlot_.series->replace(tunePlot_.points);
    tuneSamples_ += t.size();
    if (!t.empty()) {
        tunePlot_.x->setRange(0, std::max(0.1, t.back()));
        const double pad = std::max(1.0, 0.1 * (tunePlot_.max - tunePlot_.min));
        tunePlot_.y->setRange(tunePlot_.min - pad, tunePlot_.max + pad);
    }
}

void PidPanel::onTuneFinished(int c, const delta::control::RelayAnalysis& a) {
    setBusy(false);
    if (c != column())
        return;
    lastAutotune_ = a;
    tune_.result->setMessage(tr("Ku = %1 PWM/count, Tu = %2 ms (amplitude %3 counts, %4 cycles)")
                                 .arg(a.ku, 0, 'g', 4)
                                 .arg(a.tuS * 1000, 0, 'f', 1)
                                 .arg(a.amplitude, 0, 'f', 1)
                                 .arg(a.cycles));
    suggestions_.clear();
    rules_->setRowCount(0);
    for (delta::control::TuningRule rule : delta::control::kTuningRules) {
        const delta::control::PidGains g = delta::control::tune(rule, a.ku, a.tuS);
        suggestions_.push_back({rule, g});
        const int row = rules_->rowCount();
        rules_->insertRow(row);
        rules_->setItem(row, 0, new QTableWidgetItem(QString::fromUtf8(delta::control::tuningRuleName(rule))));
        rules_->setItem(row, 1, new QTableWidgetItem(QString::number(g.kp, 'g', 4)));
        rules_->setItem(row, 2, new QTableWidgetItem(QString::number(g.ki, 'g', 4)));
        rules_->setItem(row, 3, new QTableWidgetItem(QString::number(g.kd, 'g', 4)));
        auto* b = new QPushButton(tr("Apply"));
        connect(b, &QPushButton::clicked, this, [this, row] { applySuggestion(row); });
        rules_->setCellWidget(row, 4, b);
    }
    emit status(tr("Autotune done."));
    emit autotuneDone();
}

void PidPanel::onFailed(const QString& reason) {
    setBusy(false);
    stepGains_.reset();
    emit status(reason);
}

void PidPanel::setBusy(bool busy) {
    stepTest_.run->setEnabled(!busy);
    tune_.run->setEnabled(!busy);
}

void PidPanel::rebuildPlots() {
    posChart_->removeAllSeries();
    ctlChart_->removeAllSeries();
    const std::vector<const Run*> runs = runsOfColumn(column());
    double tMax = 0.1, yMin = 1e300, yMax = -1e300, eMin = 1e300, eMax = -1e300, uMin = 1e300, uMax = -1e300;
    QValueAxis* outAxis = axisY(ctlChart_, 1);
    for (std::size_t i = 0; i < runs.size(); ++i) {
        const Run& run = *runs[i];
        const QColor color = kRunColors[i % std::size(kRunColors)];
        const auto& r = run.record;
        std::vector<QPointF> sp, pos, err, out;
        for (std::size_t k = 0; k < r.size(); ++k) {
            const double t = r.timeS[k];
            sp.emplace_back(t, r.setPoint[k]);
            pos.emplace_back(t, r.position[k]);
            err.emplace_back(t, r.setPoint[k] - r.position[k]);
            tMax = std::max(tMax, t);
            yMin = std::min({yMin, r.position[k], r.setPoint[k]});
            yMax = std::max({yMax, r.position[k], r.setPoint[k]});
            eMin = std::min(eMin, err.back().y());
            eMax = std::max(eMax, err.back().y());
            if (k < r.output.size()) {
                out.emplace_back(t, r.output[k]);
                uMin = std::min(uMin, r.output[k]);
                uMax = std::max(uMax, r.output[k]);
            }
        }
        addSeries(posChart_, run.label, color, Qt::SolidLine, 1.8, pos, axisY(posChart_));
        QLineSeries* spS =
            addSeries(posChart_, tr("set point"), color.lighter(140), Qt::DashLine, 1.2, sp, axisY(posChart_));
        // The error and output entries name the run as the response plot's legend does ("run 3").
        const QString runName = run.label.section(QLatin1Char(':'), 0, 0);
        addSeries(ctlChart_, tr("error, %1").arg(runName), color, Qt::SolidLine, 1.5, err, axisY(ctlChart_));
        addSeries(ctlChart_, tr("output, %1").arg(runName), color, Qt::DotLine, 1.2, out, outAxis);
        // One legend entry per run (its gains) in the response plot.
        for (QLegendMarker* m : posChart_->legend()->markers(spS))
            m->setVisible(false);
    }
    auto pad = [](double lo, double hi, double& a, double& b) {
        if (lo > hi) {
            lo = 0;
            hi = 1;
        }
        const double p = std::max(1.0, 0.06 * (hi - lo));
        a = lo - p;
        b = hi + p;
    };
    double a = 0, b = 0;
    axisX(posChart_)->setRange(0, tMax);
    axisX(ctlChart_)->setRange(0, tMax);
    pad(yMin, yMax, a, b);
    axisY(posChart_)->setRange(a, b);
    pad(eMin, eMax, a, b);
    axisY(ctlChart_)->setRange(a, b);
    pad(uMin, uMax, a, b);
    outAxis->setRange(a, b);
}

void PidPanel::rebuildMetrics() {
    metrics_->setRowCount(0);
    for (const Run* run : runsOfColumn(column())) {
        const int row = metrics_->rowCount();
        metrics_->insertRow(row);
        const auto& m = run->metrics;
        const QStringList cells = {run->label.section(QLatin1Char(':'), 0, 0),
                                   gainsText(run->gains),
                                   m ? fmt(m->riseTimeS, 3) : QStringLiteral("—"),
                                   m ? QString::number(m->overshootPct, 'f', 1) : QStringLiteral("—"),
                                   m ? fmt(m->settlingTimeS, 3) : QStringLiteral("—"),
                                   m ? QString::number(m->steadyStateError, 'f', 1) : QStringLiteral("—"),
                                   m ? QString::number(m->iae, 'f', 1) : QStringLiteral("—")};
        for (int c = 0; c < cells.size(); ++c)
            metrics_->setItem(row, c, new QTableWidgetItem(cells[c]));
    }
}

QString PidPanel::exportCsv(const QString& path) const {
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate | QIODevice::Text))
        return tr("Cannot write %1: %2").arg(path, f.errorString());
    QTextStream out(&f);
    out << "run,column,kp,ki,kd,time_s,setpoint_counts,position_counts,error_counts,output_pwm\n";
    for (const Run* run : runsOfColumn(column())) {
        const QString head = QStringLiteral("%1,%2,%3,%4,%5")
                                 .arg(run->label.section(QLatin1Char(':'), 0, 0).section(QLatin1Char(' '), 1, 1))
                                 .arg(QChar('A' + run->column))
                                 .arg(run->gains.kp, 0, 'g', 8)
                                 .arg(run->gains.ki, 0, 'g', 8)
                                 .arg(run->gains.kd, 0, 'g', 8);
        const auto& r = run->record;
        for (std::size_t k = 0; k < r.size(); ++k) {
            out << head << ',' << QString::number(r.timeS[k], 'g', 9) << ',' << r.setPoint[k] << ',' << r.position[k]
                << ',' << (r.setPoint[k] - r.position[k]) << ',' << (k < r.output.size() ? r.output[k] : 0.0) << '\n';
        }
    }
    out.flush();
    if (f.error() != QFile::NoError)
        return tr("Cannot write %1: %2").arg(path, f.errorString());
    return {};
}

QString PidPanel::exportPng(const QString& path) {
    // The response over the error and output, each at its size on screen (at least 640×320).
    const QSize size = posView_->size().expandedTo(QSize(640, 320));
    for (QChartView* v : {posView_, ctlView_})
        if (!v->isVisible())
            v->resize(size);
    QPixmap pixmap(size.width(), size.height() * 2);
    pixmap.fill(Qt::white);
    {
        QPainter painter(&pixmap);
        posView_->render(&painter, QRectF(0, 0, size.width(), size.height()));
        ctlView_->render(&painter, QRectF(0, size.height(), size.width(), size.height()));
    }
    if (pixmap.isNull())
        return tr("Nothing to export");
    if (!pixmap.save(path, "PNG"))
        return tr("Cannot write %1").arg(path);
    return {};
}

} // namespace delta::ui
