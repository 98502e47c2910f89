// SketchCanvas: the QGraphicsView where shapes and pick/place markers are drawn over the robot's
// reachable region.
#pragma once

#include "ui/sketch/sketch_model.h"

#include <QGraphicsView>
#include <QList>
#include <QPolygonF>

#include <functional>

class QGraphicsPathItem;

namespace delta::ui {

class SketchCanvas : public QGraphicsView {
    Q_OBJECT
public:
    enum class Tool { Select, Polyline, Freehand, Line, Rectangle, Circle, Pick, Place };
    Q_ENUM(Tool)

    explicit SketchCanvas(SketchModel* model, QWidget* parent = nullptr);

    Tool tool() const { return tool_; }
    void setTool(Tool tool);
    double gridStepMm() const { return gridStepMm_; }
    void setGridStepMm(double step);
    bool snapToGrid() const { return snap_; }
    void setSnapToGrid(bool on);

    // The effective XY region at the drawing height (from core's workspace), as closed polygons,
    // and the test used to flag strokes outside it. Without a test, points are tested against the
    // polygons (odd-even rule).
    void setWorkspace(const QList<QPolygonF>& regionMm, std::function<bool(QPointF)> reachable = {});
    const QList<QPolygonF>& workspace() const { return workspace_; }

    // Shapes and markers (ids) drawn as errors because part of them leaves the workspace.
    QList<int> outsideIds() const { return outside_; }
    QList<int> selectedIds() const;
    void selectIds(const QList<int>& ids);
    void deleteSelection();
    // Ends the polyline being drawn (also: double click, Enter).
    void finishPolyline();
    void cancelDrawing();

    // View: 1 mm is `pixelsPerMm` pixels.
    double pixelsPerMm() const;
    void zoomBy(double factor);
    void fitWorkspace();

    QPointF toSketch(QPoint viewPos) const; // view pixels -> mm (snapped when snapping is on)
    QPoint toView(QPointF mm) const;        // mm -> view pixels

signals:
    void cursorMoved(QPointF mm);
    void toolChanged(delta::ui::SketchCanvas::Tool tool);
    void selectionChanged();

protected:
    void drawBackground(QPainter* painter, const QRectF& rect) override;
    void mousePressEvent(QMouseEvent* event) override;
    void mouseMoveEvent(QMouseEvent* event) override;
    void mouseReleaseEvent(QMouseEvent* event) override;
    void mouseDoubleClickEvent(QMouseEvent* event) override;
    void wheelEvent(QWheelEvent* event) override;
    void keyPressEvent(QKeyEvent* event) override;

private:
    void rebuild();
    void updatePreview(QPointF current);
    // The shape the line, rectangle or circle tool makes from a drag.
    SketchShape dragShape(QPointF from, QPointF to) const;
    bool inside(QPointF p) const;
    bool polylineInside(const QPolygonF& poly) const;
    QPointF snapped(QPointF p) const;
    int idAt(QPoint viewPos) const;

    SketchModel* model_;
    Tool tool_ = Tool::Select;
    double gridStepMm_ = 10;
    bool snap_ = true;
    QList<QPolygonF> workspace_;
    std::function<bool(QPointF)> reachable_;
    QList<int> outside_;

    // Drawing in progress.
    bool drawing_ = false;
    QList<QPointF> points_;
    QGraphicsPathItem* preview_ = nullptr;
    QList<QGraphicsItem*> shapeItems_;
    QGraphicsPathItem* workspaceItem_ = nullptr;

    // Select-tool drag.
    bool dragging_ = false;
    QPointF dragStartMm_;
    QPointF dragLastMm_;
    // Middle-button pan.
    bool panning_ = false;
    QPoint panLast_;
};

} // namespace delta::ui
