// SketchCanvas: drawing tools, selection and moves (through SketchModel's undo stack), grid, snap,
// zoom and pan.
#include "ui/sketch/sketch_canvas.h"

#include <QGraphicsEllipseItem>
#include <QGraphicsPathItem>
#include <QGraphicsScene>
#include <QGraphicsSimpleTextItem>
#include <QKeyEvent>
#include <QMouseEvent>
#include <QScrollBar>
#include <QStyleOptionGraphicsItem>
#include <QWheelEvent>
#include <QtMath>

#include <algorithm>
#include <cmath>

namespace delta::ui {

namespace {
constexpr int kIdRole = 0;
const QColor kStrokeColor(0x20, 0x40, 0x90);
const QColor kErrorColor(0xd0, 0x20, 0x20);
const QColor kPickColor(0x10, 0x90, 0x40);
const QColor kPlaceColor(0x20, 0x60, 0xc0);
const QColor kSelectColor(0xff, 0x90, 0x00);

QPen cosmetic(const QColor& c, double width, Qt::PenStyle style = Qt::SolidLine) {
    QPen p(c, width, style, Qt::RoundCap, Qt::RoundJoin);
    p.setCosmetic(true);
    return p;
}

SketchPolyline polylineOf(const QList<QPointF>& points, bool closed) {
    SketchPolyline p;
    for (QPointF q : points)
        p.points.push_back(toMm(q));
    p.closed = closed;
    return p;
}

QPainterPath pathOf(const QPolygonF& poly) {
    QPainterPath path;
    if (!poly.isEmpty()) {
        path.moveTo(poly.front());
        for (qsizetype i = 1; i < poly.size(); ++i)
            path.lineTo(poly[i]);
    }
    return path;
}

// A shape on the canvas; shows its selection in the selection colour.
class ShapeItem : public QGraphicsPathItem {
public:
    ShapeItem(const QPainterPath& path, QColor color) : QGraphicsPathItem(path), color_(color) {
        setFlag(ItemIsSelectable);
        setPen(cosmetic(color_, 2));
    }
    QPainterPath shape() const override {
        // A generous hit area around the stroke (about 6 px at the current zoom).
        QPainterPathStroker stroker;
        const double scale = scene() && !scene()->views().isEmpty() ? scene()->views().front()->transform().m11() : 1.0;
        stroker.setWidth(12.0 / qMax(1e-6, std::abs(scale)));
        return stroker.createStroke(path());
    }
    void paint(QPainter* painter, const QStyleOptionGraphicsItem* option, QWidget* widget) override {
        setPen(cosmetic(isSelected() ? kSelectColor : color_, isSelected() ? 3 : 2));
        QStyleOptionGraphicsItem o(*option);
        o.state &= ~QStyle::State_Selected;
        QGraphicsPathItem::paint(painter, &o, widget);
    }

private:
    QColor color_;
};
} // namespace

SketchCanvas::SketchCanvas(SketchModel* model, QWidget* parent) : QGraphicsView(parent), model_(model) {
    setObjectName(QStringLiteral("sketchCanvas"));
    auto* scene = new QGraphicsScene(this);
    scene->setSceneRect(-1000, -1000, 2000, 2000);
    setScene(scene);
    setRenderHint(QPainter::Antialiasing);
    setMouseTracking(true);
    setTransformationAnchor(QGraphicsView::AnchorUnderMouse);
    setViewportUpdateMode(QGraphicsView::FullViewportUpdate);
    setFocusPolicy(Qt::StrongFocus);
    setMinimumSize(240, 160);
    // Robot frame: +Y up on the screen.
    setTransform(QTransform::fromScale(2.0, -2.0));

    workspaceItem_ = scene->addPath(QPainterPath(), cosmetic(QColor(0x40, 0x90, 0x40), 1.5, Qt::DashLine),
                                    QBrush(QColor(0x60, 0xc0, 0x60, 0x20)));
    workspaceItem_->setZValue(-10);
    preview_ = scene->addPath(QPainterPath(), cosmetic(QColor(0x60, 0x60, 0x60), 1.5, Qt::DashLine));
    preview_->setZValue(10);

    connect(model_, &SketchModel::changed, this, &SketchCanvas::rebuild);
    connect(scene, &QGraphicsScene::selectionChanged, this, &SketchCanvas::selectionChanged);
    rebuild();
}

void SketchCanvas::setTool(Tool tool) {
    if (tool == tool_)
        return;
    cancelDrawing();
    tool_ = tool;
    setDragMode(QGraphicsView::NoDrag);
    viewport()->setCursor(tool == Tool::Select ? Qt::ArrowCursor : Qt::CrossCursor);
    emit toolChanged(tool);
}

void SketchCanvas::setGridStepMm(double step) {
    if (step > 0) {
        gridStepMm_ = step;
        viewport()->update();
    }
}

void SketchCanvas::setSnapToGrid(bool on) {
    snap_ = on;
}

void SketchCanvas::setWorkspace(const QList<QPolygonF>& regionMm, std::function<bool(QPointF)> reachable) {
    workspace_ = regionMm;
    reachable_ = std::move(reachable);
    QPainterPath path;
    path.setFillRule(Qt::OddEvenFill);
    for (const QPolygonF& poly : regionMm) {
        path.addPolygon(poly);
        path.closeSubpath();
    }
    workspaceItem_->setPath(path);
    rebuild();
}

bool SketchCanvas::inside(QPointF p) const {
    if (reachable_)
        return reachable_(p);
    if (workspace_.isEmpty())
        return true;
    int count = 0;
    for (const QPolygonF& poly : workspace_)
        if (poly.containsPoint(p, Qt::OddEvenFill))
            ++count;
    return count % 2 == 1;
}

bool SketchCanvas::polylineInside(const QPolygonF& poly) const {
    if (poly.isEmpty())
        return true;
    if (!inside(poly.front()))
        return false;
    // Sample every segment at 1 mm so that a chord cutting a concave edge is caught too.
    for (qsizetype i = 1; i < poly.size(); ++i) {
        const QPointF a = poly[i - 1], b = poly[i];
        const double len = std::hypot(b.x() - a.x(), b.y() - a.y());
        const int n = qMax(1, int(std::ceil(len)));
        for (int k = 1; k <= n; ++k)
            if (!inside(a + (b - a) * (double(k) / n)))
                return false;
    }
    return true;
}

void SketchCanvas::rebuild() {
    const QList<int> selected = selectedIds();
    for (QGraphicsItem* item : std::as_const(shapeItems_)) {
        scene()->removeItem(item);
        delete item;
    }
    shapeItems_.clear();
    outside_.clear();
    const double toleranceMm = model_->sketch().drawing.toleranceMm;
    for (std::size_t i = 0; i < model_->shapes().size(); ++i) {
        const int id = model_->shapeIds()[qsizetype(i)];
        const QPolygonF poly = outlineOf(model_->shapes()[i], toleranceMm);
        const bool ok = polylineInside(poly);
        if (!ok)
            outside_ << id;
        auto* item = new ShapeItem(pathOf(poly), ok ? kStrokeColor : kErrorColor);
        item->setData(kIdRole, id);
        item->setToolTip(ok ? QString() : tr("Part of this shape is outside the workspace at the drawing height"));
        scene()->addItem(item);
        shapeItems_ << item;
    }
    int pick = 0, place = 0;
    for (const SketchMarker& m : model_->markers()) {
        const bool ok = inside(m.position);
        if (!ok)
            outside_ << m.id;
        const bool isPick = m.kind == MarkerKind::Pick;
        const QColor color = ok ? (isPick ? kPickColor : kPlaceColor) : kErrorColor;
        QPainterPath path;
        if (isPick)
            path.addEllipse(m.position, 6, 6);
        else
            path.addRect(QRectF(m.position - QPointF(6, 6), QSizeF(12, 12)));
        path.moveTo(m.position - QPointF(3, 0));
        path.lineTo(m.position + QPointF(3, 0));
        path.moveTo(m.position - QPointF(0, 3));
        path.lineTo(m.position + QPointF(0, 3));
        auto* item = new ShapeItem(path, color);
        item->setData(kIdRole, m.id);
        auto* label = new QGraphicsSimpleTextItem(
            (isPick ? tr("Pick %1").arg(++pick) : tr("Place %1").arg(++place)) + tr(" · Z %1").arg(m.zMm), item);
        label->setFlag(QGraphicsItem::ItemIgnoresTransformations);
        label->setBrush(color);
        label->setPos(m.position + QPointF(7, 7));
        scene()->addItem(item);
        shapeItems_ << item;
    }
    selectIds(selected);
    viewport()->update();
}

QList<int> SketchCanvas::selectedIds() const {
    QList<int> ids;
    for (QGraphicsItem* item : scene()->selectedItems())
        if (item->data(kIdRole).isValid())
            ids << item->data(kIdRole).toInt();
    return ids;
}

void SketchCanvas::selectIds(const QList<int>& ids) {
    for (QGraphicsItem* item : std::as_const(shapeItems_))
        item->setSelected(ids.contains(item->data(kIdRole).toInt()));
}

void SketchCanvas::deleteSelection() {
    model_->removeItems(selectedIds());
}

double SketchCanvas::pixelsPerMm() const {
    return transform().m11();
}

void SketchCanvas::zoomBy(double factor) {
    const double next = pixelsPerMm() * factor;
    if (next < 0.1 || next > 200)
        return;
    scale(factor, factor);
}

void SketchCanvas::fitWorkspace() {
    QRectF r = workspaceItem_->path().boundingRect();
    if (r.isEmpty())
        r = QRectF(-200, -200, 400, 400);
    const QRectF target = r.adjusted(-20, -20, 20, 20);
    const double s = qMin(viewport()->width() / target.width(), viewport()->height() / target.height());
    setTransform(QTransform::fromScale(s, -s));
    centerOn(target.center());
}

QPointF SketchCanvas::snapped(QPointF p) const {
    if (!snap_ || gridStepMm_ <= 0)
        return p;
    return {std::round(p.x() / gridStepMm_) * gridStepMm_, std::round(p.y() / gridStepMm_) * gridStepMm_};
}

QPointF SketchCanvas::toSketch(QPoint viewPos) const {
    return snapped(mapToScene(viewPos));
}

QPoint SketchCanvas::toView(QPointF mm) const {
    return mapFromScene(mm);
}

int SketchCanvas::idAt(QPoint viewPos) const {
    for (QGraphicsItem* item : items(viewPos)) {
        QGraphicsItem* top = item->parentItem() ? item->parentItem() : item;
        if (top->data(kIdRole).isValid())
            return top->data(kIdRole).toInt();
    }
    return 0;
}

void SketchCanvas::drawBackground(QPainter* painter, const QRectF& rect) {
    painter->fillRect(rect, QColor(0xfb, 0xfb, 0xf8));
    double step = gridStepMm_;
    while (step * pixelsPerMm() < 6)
        step *= 5;
    const double left = std::floor(rect.left() / step) * step;
    const double bottom = std::floor(rect.top() / step) * step;
    QPen minor = cosmetic(QColor(0xe4, 0xe4, 0xe0), 1);
    QPen major = cosmetic(QColor(0xcc, 0xcc, 0xc6), 1);
    for (double x = left; x <= rect.right(); x += step) {
        const bool isMajor = std::abs(std::remainder(x, step * 5)) < step * 0.01;
        painter->setPen(isMajor ? major : minor);
        painter->drawLine(QPointF(x, rect.top()), QPointF(x, rect.bottom()));
    }
    for (double y = bottom; y <= rect.bottom(); y += step) {
        const bool isMajor = std::abs(std::remainder(y, step * 5)) < step * 0.01;
        painter->setPen(isMajor ? major : minor);
        painter->drawLine(QPointF(rect.left(), y), QPointF(rect.right(), y));
    }
    painter->setPen(cosmetic(QColor(0xa0, 0x70, 0x70), 1));
    painter->drawLine(QPointF(rect.left(), 0), QPointF(rect.right(), 0));
    painter->setPen(cosmetic(QColor(0x70, 0xa0, 0x70), 1));
    painter->drawLine(QPointF(0, rect.top()), QPointF(0, rect.bottom()));
}

SketchShape SketchCanvas::dragShape(QPointF from, QPointF to) const {
    switch (tool_) {
    case Tool::Rectangle:
        return rectThrough(toMm(from), toMm(to));
    case Tool::Circle:
        return circleThrough(toMm(from), toMm(to));
    default:
        return SketchLine{toMm(from), toMm(to)};
    }
}

void SketchCanvas::updatePreview(QPointF current) {
    QPainterPath path;
    switch (tool_) {
    case Tool::Polyline:
    case Tool::Freehand: {
        QPolygonF poly(points_.begin(), points_.end());
        if (tool_ == Tool::Polyline)
            poly << current;
        path = pathOf(poly);
        break;
    }
    case Tool::Line:
    case Tool::Rectangle:
    case Tool::Circle: {
        path = pathOf(outlineOf(dragShape(points_.value(0), current), model_->sketch().drawing.toleranceMm));
        break;
    }
    default:
        break;
    }
    preview_->setPath(path);
}

void SketchCanvas::mousePressEvent(QMouseEvent* event) {
    if (event->button() == Qt::MiddleButton) {
        panning_ = true;
        panLast_ = event->pos();
        viewport()->setCursor(Qt::ClosedHandCursor);
        return;
    }
    if (event->button() == Qt::RightButton) {
        if (tool_ == Tool::Polyline && drawing_)
            finishPolyline();
        else
            cancelDrawing();
        return;
    }
    if (event->button() != Qt::LeftButton)
        return;
    const QPointF p = toSketch(event->pos());
    switch (tool_) {
    case Tool::Select: {
        const int id = idAt(event->pos());
        if (id == 0) {
            setDragMode(QGraphicsView::RubberBandDrag);
            QGraphicsView::mousePressEvent(event);
            return;
        }
        if (!selectedIds().contains(id)) {
            if (!(event->modifiers() & Qt::ControlModifier))
                scene()->clearSelection();
            selectIds(selectedIds() << id);
        }
        dragging_ = true;
        dragStartMm_ = dragLastMm_ = p;
        return;
    }
    case Tool::Pick:
    case Tool::Place:
        model_->addMarker(tool_ == Tool::Pick ? MarkerKind::Pick : MarkerKind::Place, p);
        return;
    case Tool::Polyline:
        if (!drawing_) {
            drawing_ = true;
            points_ = {p};
        } else if (points_.back() != p) {
            points_ << p;
        }
        updatePreview(p);
        return;
    case Tool::Freehand:
        drawing_ = true;
        points_ = {mapToScene(event->pos())};
        updatePreview(p);
        return;
    case Tool::Line:
    case Tool::Rectangle:
    case Tool::Circle:
        drawing_ = true;
        points_ = {p};
        updatePreview(p);
        return;
    }
}

void SketchCanvas::mouseMoveEvent(QMouseEvent* event) {
    const QPointF raw = mapToScene(event->pos());
    const QPointF p = snapped(raw);
    emit cursorMoved(p);
    if (panning_) {
        const QPoint d = event->pos() - panLast_;
        panLast_ = event->pos();
        horizontalScrollBar()->setValue(horizontalScrollBar()->value() - d.x());
        verticalScrollBar()->setValue(verticalScrollBar()->value() - d.y());
        return;
    }
    if (tool_ == Tool::Select) {
        if (dragging_) {
            const QPointF d = p - dragLastMm_;
            dragLastMm_ = p;
            for (QGraphicsItem* item : scene()->selectedItems())
                item->moveBy(d.x(), d.y());
            return;
        }
        QGraphicsView::mouseMoveEvent(event);
        return;
    }
    if (!drawing_)
        return;
    if (tool_ == Tool::Freehand) {
        // Keep points about 1 mm apart: fine enough for a pen, small enough for the job.
        const QPointF last = points_.back();
        if (std::hypot(raw.x() - last.x(), raw.y() - last.y()) >= 1.0)
            points_ << raw;
    }
    updatePreview(p);
}

void SketchCanvas::mouseReleaseEvent(QMouseEvent* event) {
    if (event->button() == Qt::MiddleButton && panning_) {
        panning_ = false;
        viewport()->setCursor(tool_ == Tool::Select ? Qt::ArrowCursor : Qt::CrossCursor);
        return;
    }
    if (event->button() != Qt::LeftButton)
        return;
    const QPointF p = toSketch(event->pos());
    switch (tool_) {
    case Tool::Select:
        if (dragging_) {
            dragging_ = false;
            const QPointF d = dragLastMm_ - dragStartMm_;
            if (d.isNull())
                return;
            model_->moveItems(selectedIds(), d);
            return;
        }
        QGraphicsView::mouseReleaseEvent(event);
        setDragMode(QGraphicsView::NoDrag);
        return;
    case Tool::Freehand:
        if (drawing_) {
            const QPointF last = mapToScene(event->pos());
            if (points_.back() != last)
                points_ << last;
            if (points_.size() >= 2)
                model_->addShape(polylineOf(points_, false));
            cancelDrawing();
        }
        return;
    case Tool::Line:
    case Tool::Rectangle:
    case Tool::Circle:
        if (drawing_) {
            if (p != points_.front())
                model_->addShape(dragShape(points_.front(), p));
            cancelDrawing();
        }
        return;
    default:
        return;
    }
}

void SketchCanvas::mouseDoubleClickEvent(QMouseEvent* event) {
    if (tool_ == Tool::Polyline && drawing_) {
        finishPolyline();
        return;
    }
    QGraphicsView::mouseDoubleClickEvent(event);
}

void SketchCanvas::finishPolyline() {
    if (tool_ != Tool::Polyline || !drawing_)
        return;
    QList<QPointF> pts = points_;
    // A double click adds its point twice: drop repeats.
    pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
    bool closed = false;
    if (pts.size() > 3 && pts.front() == pts.back()) {
        pts.removeLast();
        closed = true;
    }
    if (pts.size() >= 2)
        model_->addShape(polylineOf(pts, closed));
    cancelDrawing();
}

void SketchCanvas::cancelDrawing() {
    drawing_ = false;
    points_.clear();
    preview_->setPath(QPainterPath());
}

void SketchCanvas::wheelEvent(QWheelEvent* event) {
    const double steps = event->angleDelta().y() / 120.0;
    if (steps != 0)
        zoomBy(std::pow(1.2, steps));
    event->accept();
}

void SketchCanvas::keyPressEvent(QKeyEvent* event) {
    switch (event->key()) {
    case Qt::Key_Return:
    case Qt::Key_Enter:
        finishPolyline();
        return;
    case Qt::Key_Backspace:
        if (tool_ == Tool::Polyline && drawing_ && points_.size() > 1) {
            points_.removeLast();
            updatePreview(points_.back());
            return;
        }
        break;
    case Qt::Key_Plus:
        zoomBy(1.25);
        return;
    case Qt::Key_Minus:
        zoomBy(0.8);
        return;
    default:
        break;
    }
    // Arrows and Page Up/Down are not scrolled here: they belong to the jog panel's rule.
    QWidget::keyPressEvent(event);
}

} // namespace delta::ui
