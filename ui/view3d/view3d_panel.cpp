// View3dPanel: toolbar (camera presets, layers) over the VTK view; state and job updates with coalesced redraws.
#include "ui/view3d/view3d_panel.h"

#include "core/program/program.h"
#include "ui/view3d/trace_actor.h"
#include "ui/view3d/vtk_widget.h"
#include "ui/view3d/workspace_scene.h"

#include <QAction>
#include <QCheckBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QToolBar>
#include <QToolButton>
#include <QVBoxLayout>

namespace delta::ui {

View3dPanel::View3dPanel(const RobotProfile& profile, QWidget* parent) : QWidget(parent) {
    view_ = new VtkWidget(this);
    scene_ = std::make_unique<WorkspaceScene>(view_->renderer(), profile);
    trace_ = std::make_unique<TraceActor>(view_->renderer());

    // A tool bar: what does not fit the dock's width goes behind its » button.
    auto* bar = new QToolBar(this);
    bar->setObjectName(QStringLiteral("view3dBar"));
    bar->setIconSize(QSize(16, 16));
    auto button = [&](const QString& text, const QString& tip, void (View3dPanel::*slot)()) {
        auto* b = new QToolButton;
        b->setText(text);
        b->setToolTip(tip);
        b->setAutoRaise(true);
        connect(b, &QToolButton::clicked, this, slot);
        bar->addWidget(b);
    };
    button(tr("Iso"), tr("Isometric view"), &View3dPanel::viewIso);
    button(tr("Top"), tr("View from above"), &View3dPanel::viewTop);
    button(tr("Front"), tr("View from the front (−Y)"), &View3dPanel::viewFront);
    button(tr("Reset"), tr("Fit the robot into the view"), &View3dPanel::resetCamera);
    bar->addSeparator();
    path_ = new QCheckBox(tr("Toolpath"));
    path_->setChecked(true);
    workspace_ = new QCheckBox(tr("Workspace"));
    workspace_->setToolTip(tr("Reachable volume, tinted by the Jacobian condition number"));
    xy_ = new QCheckBox(tr("XY region at Z"));
    xy_->setToolTip(tr("Reachable region at the effector's height, tinted by the condition number"));
    traced_ = new QCheckBox(tr("Drawn path"));
    traced_->setToolTip(tr("The path the robot drew (its trace), coloured by its distance from the toolpath"));
    traced_->setChecked(true);
    for (QCheckBox* c : {path_, workspace_, xy_})
        bar->addWidget(c);
    tracedAction_ = bar->addWidget(traced_);
    tracedAction_->setVisible(false);
    connect(traced_, &QCheckBox::toggled, this, [this](bool on) {
        trace_->setVisible(on);
        scheduleRender();
    });
    auto* spacer = new QWidget;
    spacer->setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Preferred);
    bar->addWidget(spacer);
    info_ = new QLabel;
    bar->addWidget(info_);
    connect(path_, &QCheckBox::toggled, this, &View3dPanel::setToolpathVisible);
    connect(workspace_, &QCheckBox::toggled, this, &View3dPanel::setWorkspaceVisible);
    connect(xy_, &QCheckBox::toggled, this, &View3dPanel::setXyRegionVisible);

    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(0, 0, 0, 0);
    layout->setSpacing(0);
    layout->addWidget(bar);
    layout->addWidget(view_, 1);

    renderTimer_.setSingleShot(true);
    renderTimer_.setInterval(33);
    connect(&renderTimer_, &QTimer::timeout, view_, qOverload<>(&QWidget::update));
    updateInfo();
}

View3dPanel::~View3dPanel() {
    // The scene removes its actors from the view's renderer: it goes first.
    trace_.reset();
    scene_.reset();
}

void View3dPanel::traceChanged() {
    tracedAction_->setVisible(trace_->pointCount() > 0);
    scheduleRender();
}

void View3dPanel::scheduleRender() {
    if (!renderTimer_.isActive())
        renderTimer_.start();
}

void View3dPanel::updateInfo() {
    if (!poseKnown_) {
        info_->setText(tr("robot position unknown (model shown at home)"));
        return;
    }
    const Eigen::Vector3d p = scene_->effectorPosition();
    info_->setText(tr("X %1  Y %2  Z %3 mm").arg(p.x(), 0, 'f', 1).arg(p.y(), 0, 'f', 1).arg(p.z(), 0, 'f', 1));
}

void View3dPanel::setPoseKnown(bool known) {
    if (known == poseKnown_)
        return;
    poseKnown_ = known;
    updateInfo();
}

void View3dPanel::setProfile(const RobotProfile& profile) {
    scene_->setProfile(profile);
    updateInfo();
    scheduleRender();
}

void View3dPanel::setProgram(const Program& program) {
    scene_->setProgram(program);
    scheduleRender();
}

void View3dPanel::clearProgram() {
    scene_->clearProgram();
    scheduleRender();
}

void View3dPanel::setProgress(qint64 stepsDone) {
    scene_->setProgress(std::size_t(std::max<qint64>(0, stepsDone)));
    scheduleRender();
}

void View3dPanel::setCounts(const std::array<qint32, 3>& counts) {
    if (scene_->setCounts({counts[0], counts[1], counts[2]})) {
        updateInfo();
        scheduleRender();
    }
}

void View3dPanel::setDrops(double a, double b, double c) {
    if (scene_->setDrops(Drops(a, b, c))) {
        updateInfo();
        scheduleRender();
    }
}

void View3dPanel::setEffectorPosition(double xMm, double yMm, double zMm) {
    if (scene_->setEffectorPosition(Eigen::Vector3d(xMm, yMm, zMm))) {
        updateInfo();
        scheduleRender();
    }
}

void View3dPanel::setWorkspaceVisible(bool visible) {
    scene_->setWorkspaceVisible(visible);
    if (workspace_->isChecked() != visible)
        workspace_->setChecked(visible);
    scheduleRender();
}

void View3dPanel::setXyRegionVisible(bool visible) {
    scene_->setXyRegionVisible(visible);
    if (xy_->isChecked() != visible)
        xy_->setChecked(visible);
    scheduleRender();
}

void View3dPanel::setToolpathVisible(bool visible) {
    scene_->setToolpathVisible(visible);
    if (path_->isChecked() != visible)
        path_->setChecked(visible);
    scheduleRender();
}

void View3dPanel::viewIso() {
    scene_->setView(WorkspaceScene::View::Iso);
    scheduleRender();
}
void View3dPanel::viewTop() {
    scene_->setView(WorkspaceScene::View::Top);
    scheduleRender();
}
void View3dPanel::viewFront() {
    scene_->setView(WorkspaceScene::View::Front);
    scheduleRender();
}
void View3dPanel::resetCamera() {
    scene_->resetCamera();
    scheduleRender();
}

} // namespace delta::ui
