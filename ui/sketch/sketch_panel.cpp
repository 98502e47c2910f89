// SketchPanel: lays out the canvas and its controls; heights are edited through the model's undo
// stack.
#include "ui/sketch/sketch_panel.h"

#include <QAction>
#include <QActionGroup>
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QToolBar>
#include <QVBoxLayout>

#include <cmath>
#include <limits>

namespace delta::ui {

SketchPanel::SketchPanel(SketchModel* model, QWidget* parent)
    : QWidget(parent), model_(model), canvas_(new SketchCanvas(model, this)), tools_(new QActionGroup(this)),
      penDown_(new QDoubleSpinBox(this)), penUp_(new QDoubleSpinBox(this)), grid_(new QComboBox(this)),
      snap_(new QCheckBox(tr("Snap"), this)), status_(new QLabel(this)) {
    setObjectName(QStringLiteral("sketchPanel"));
    QToolBar* bar = buildToolBar();
    QToolBar* opts = buildOptionsBar();

    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(0, 0, 0, 0);
    layout->setSpacing(2);
    layout->addWidget(bar);
    layout->addWidget(opts);
    layout->addWidget(canvas_, 1);
    layout->addWidget(status_);
    status_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred); // a long count never widens the window

    connect(grid_, &QComboBox::currentIndexChanged, this,
            [this] { canvas_->setGridStepMm(grid_->currentData().toDouble()); });
    connect(snap_, &QCheckBox::toggled, canvas_, &SketchCanvas::setSnapToGrid);
    connect(penDown_, &QDoubleSpinBox::valueChanged, this, &SketchPanel::pushHeights);
    connect(penUp_, &QDoubleSpinBox::valueChanged, this, &SketchPanel::pushHeights);
    connect(model_, &SketchModel::heightsChanged, this, &SketchPanel::updateHeightsFromModel);
    connect(model_, &SketchModel::changed, this, &SketchPanel::updateStatus);
    connect(canvas_, &SketchCanvas::cursorMoved, this, &SketchPanel::updateStatus);
    updateHeightsFromModel();
    updateStatus();
}

QToolBar* SketchPanel::buildToolBar() {
    auto* bar = new QToolBar(this);
    bar->setIconSize(QSize(18, 18));
    bar->setToolButtonStyle(Qt::ToolButtonTextOnly);
    struct ToolDef {
        SketchCanvas::Tool tool;
        QString name;
        QString key;
    };
    const ToolDef defs[] = {
        {SketchCanvas::Tool::Select, tr("Select"), QStringLiteral("S")},
        {SketchCanvas::Tool::Polyline, tr("Polyline"), QStringLiteral("P")},
        {SketchCanvas::Tool::Freehand, tr("Freehand"), QStringLiteral("F")},
        {SketchCanvas::Tool::Line, tr("Line"), QStringLiteral("L")},
        {SketchCanvas::Tool::Rectangle, tr("Rectangle"), QStringLiteral("R")},
        {SketchCanvas::Tool::Circle, tr("Circle"), QStringLiteral("C")},
        {SketchCanvas::Tool::Pick, tr("Pick"), QStringLiteral("K")},
        {SketchCanvas::Tool::Place, tr("Place"), QStringLiteral("D")},
    };
    for (const ToolDef& d : defs) {
        QAction* a = bar->addAction(d.name);
        a->setCheckable(true);
        a->setData(int(d.tool));
        a->setShortcut(QKeySequence(d.key));
        a->setShortcutContext(Qt::WidgetWithChildrenShortcut);
        a->setToolTip(tr("%1 (%2)").arg(d.name, d.key));
        a->setObjectName(QStringLiteral("tool") + QString::number(int(d.tool)));
        tools_->addAction(a);
        addAction(a);
        if (d.tool == SketchCanvas::Tool::Select)
            a->setChecked(true);
        if (d.tool == SketchCanvas::Tool::Circle)
            bar->addSeparator();
    }
    connect(tools_, &QActionGroup::triggered, this,
            [this](QAction* a) { canvas_->setTool(SketchCanvas::Tool(a->data().toInt())); });
    connect(canvas_, &SketchCanvas::toolChanged, this, [this](SketchCanvas::Tool t) {
        if (QAction* a = toolAction(t))
            a->setChecked(true);
    });
    auto* fit = new QAction(tr("Fit"), this);
    fit->setToolTip(tr("Zoom to the workspace"));
    bar->addSeparator();
    bar->addAction(fit);
    connect(fit, &QAction::triggered, canvas_, &SketchCanvas::fitWorkspace);
    return bar;
}

QToolBar* SketchPanel::buildOptionsBar() {
    // Grid and heights in a second tool bar: on a narrow canvas the rest goes behind its ».
    auto* opts = new QToolBar(this);
    opts->setObjectName(QStringLiteral("sketchOptionsBar"));
    opts->addWidget(new QLabel(tr("Grid:"), this));
    for (double step : {1.0, 5.0, 10.0, 20.0})
        grid_->addItem(tr("%1 mm").arg(step), step);
    grid_->setCurrentIndex(2);
    opts->addWidget(grid_);
    snap_->setChecked(true);
    opts->addWidget(snap_);
    opts->addSeparator();
    opts->addWidget(new QLabel(tr("Pen down Z:"), this));
    for (QDoubleSpinBox* s : {penDown_, penUp_}) {
        s->setRange(-100, 600);
        s->setDecimals(1);
        s->setSuffix(tr(" mm"));
        s->setKeyboardTracking(false);
    }
    penDown_->setObjectName(QStringLiteral("penDownZ"));
    penUp_->setObjectName(QStringLiteral("penUpZ"));
    opts->addWidget(penDown_);
    opts->addWidget(new QLabel(tr("Pen up Z:"), this));
    opts->addWidget(penUp_);
    return opts;
}

QAction* SketchPanel::toolAction(SketchCanvas::Tool tool) const {
    for (QAction* a : tools_->actions())
        if (a->data().toInt() == int(tool))
            return a;
    return nullptr;
}

void SketchPanel::setWorkspaceProvider(RegionAtZ region, ReachableAt reachable) {
    region_ = std::move(region);
    reachable_ = std::move(reachable);
    regionZ_ = std::numeric_limits<double>::quiet_NaN();
    refreshWorkspace();
}

void SketchPanel::refreshWorkspace() {
    const double z = model_->heights().penDownZMm;
    if (!region_ || z == regionZ_)
        return;
    regionZ_ = z;
    ReachableAt reach = reachable_;
    canvas_->setWorkspace(region_(z), reach
                                          ? std::function<bool(QPointF)>([reach, z](QPointF p) { return reach(p, z); })
                                          : std::function<bool(QPointF)>());
    updateStatus();
}

void SketchPanel::updateHeightsFromModel() {
    const QSignalBlocker b1(penDown_), b2(penUp_);
    penDown_->setValue(model_->heights().penDownZMm);
    penUp_->setValue(model_->heights().penUpZMm);
    refreshWorkspace();
}

void SketchPanel::pushHeights() {
    SketchHeights h = model_->heights();
    h.penDownZMm = penDown_->value();
    h.penUpZMm = penUp_->value();
    model_->setHeights(h);
}

void SketchPanel::updateStatus() {
    const int outside = int(canvas_->outsideIds().size());
    QString text = tr("%n shape(s)", nullptr, int(model_->shapes().size())) + QStringLiteral(" · ") +
                   tr("%n marker(s)", nullptr, int(model_->markers().size()));
    if (outside > 0)
        text += QStringLiteral(" · <span style='color:#c02020'>") +
                tr("%n item(s) outside the workspace at Z %1 mm", nullptr, outside).arg(model_->heights().penDownZMm) +
                QStringLiteral("</span>");
    status_->setText(text);
}

} // namespace delta::ui
