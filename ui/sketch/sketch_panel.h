// SketchPanel: the sketch canvas with its tool bar (tools, grid, snap, pen heights, zoom).
#pragma once

#include "ui/sketch/sketch_canvas.h"

#include <QWidget>

#include <functional>

class QActionGroup;
class QDoubleSpinBox;
class QComboBox;
class QCheckBox;
class QLabel;
class QToolBar;

namespace delta::ui {

class SketchPanel : public QWidget {
    Q_OBJECT
public:
    // regionAtZ: the effective XY region at a height (core's workspace), reachableAt: its point
    // test.
    using RegionAtZ = std::function<QList<QPolygonF>(double zMm)>;
    using ReachableAt = std::function<bool(QPointF xyMm, double zMm)>;

    explicit SketchPanel(SketchModel* model, QWidget* parent = nullptr);

    SketchCanvas* canvas() const { return canvas_; }
    SketchModel* model() const { return model_; }
    void setWorkspaceProvider(RegionAtZ region, ReachableAt reachable);
    // Recomputes the outline at the current drawing height.
    void refreshWorkspace();
    QAction* toolAction(SketchCanvas::Tool tool) const;
    QDoubleSpinBox* penDownSpin() const { return penDown_; }
    QDoubleSpinBox* penUpSpin() const { return penUp_; }

private:
    QToolBar* buildToolBar();    // the drawing tools and Fit
    QToolBar* buildOptionsBar(); // grid, snap, pen heights
    void updateHeightsFromModel();
    void pushHeights();
    void updateStatus();

    SketchModel* model_;
    SketchCanvas* canvas_;
    QActionGroup* tools_;
    QDoubleSpinBox* penDown_;
    QDoubleSpinBox* penUp_;
    QComboBox* grid_;
    QCheckBox* snap_;
    QLabel* status_;
    RegionAtZ region_;
    ReachableAt reachable_;
    double regionZ_ = std::numeric_limits<double>::quiet_NaN();
};

} // namespace delta::ui
