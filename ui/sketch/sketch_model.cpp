// SketchModel: shape storage and the QUndoCommands that edit it.
#include "ui/sketch/sketch_model.h"

#include <QCoreApplication>
#include <QtMath>

#include <algorithm>
#include <cmath>

namespace delta::ui {

QPolygonF SketchShape::outline(int segments) const {
    QPolygonF poly;
    switch (kind) {
    case ShapeKind::Polyline:
    case ShapeKind::Freehand:
    case ShapeKind::Line:
        for (const QPointF& p : points)
            poly << p;
        if (closed && poly.size() > 2)
            poly << poly.front();
        break;
    case ShapeKind::Rectangle:
        if (points.size() >= 2) {
            const QPointF a = points[0], b = points[1];
            poly << a << QPointF(b.x(), a.y()) << b << QPointF(a.x(), b.y()) << a;
        }
        break;
    case ShapeKind::Circle:
        if (points.size() >= 2) {
            const QPointF c = points[0];
            const QPointF d = points[1] - c;
            const double r = std::hypot(d.x(), d.y());
            const double start = std::atan2(d.y(), d.x());
            for (int i = 0; i <= segments; ++i) {
                const double a = start + 2 * M_PI * i / segments;
                poly << c + QPointF(r * std::cos(a), r * std::sin(a));
            }
        }
        break;
    }
    return poly;
}

namespace {

class AddShapeCommand : public QUndoCommand {
public:
    AddShapeCommand(SketchModel* m, SketchShape s) : m_(m), s_(std::move(s)) {
        setText(QCoreApplication::translate("delta::ui::SketchModel", "Add shape"));
    }
    void redo() override { m_->insertShapeRaw(s_); }
    void undo() override { m_->removeRaw(s_.id); }

private:
    SketchModel* m_;
    SketchShape s_;
};

class AddMarkerCommand : public QUndoCommand {
public:
    AddMarkerCommand(SketchModel* m, SketchMarker s) : m_(m), s_(s) {
        setText(s.kind == MarkerKind::Pick ? QCoreApplication::translate("delta::ui::SketchModel", "Add pick marker")
                                           : QCoreApplication::translate("delta::ui::SketchModel", "Add place marker"));
    }
    void redo() override { m_->insertMarkerRaw(s_); }
    void undo() override { m_->removeRaw(s_.id); }

private:
    SketchModel* m_;
    SketchMarker s_;
};

class RemoveCommand : public QUndoCommand {
public:
    RemoveCommand(SketchModel* m, const QList<int>& ids) : m_(m) {
        setText(QCoreApplication::translate("delta::ui::SketchModel", "Delete"));
        for (int id : ids) {
            if (const int i = m->indexOfShape(id); i >= 0)
                shapes_.append({i, m->shapes()[i]});
            if (const int i = m->indexOfMarker(id); i >= 0)
                markers_.append({i, m->markers()[i]});
        }
        std::sort(shapes_.begin(), shapes_.end(), [](auto& a, auto& b) { return a.first < b.first; });
        std::sort(markers_.begin(), markers_.end(), [](auto& a, auto& b) { return a.first < b.first; });
    }
    void redo() override {
        for (const auto& s : shapes_)
            m_->removeRaw(s.second.id);
        for (const auto& s : markers_)
            m_->removeRaw(s.second.id);
    }
    void undo() override {
        for (const auto& s : shapes_)
            m_->insertShapeRaw(s.second, s.first);
        for (const auto& s : markers_)
            m_->insertMarkerRaw(s.second, s.first);
    }
    bool empty() const { return shapes_.isEmpty() && markers_.isEmpty(); }

private:
    SketchModel* m_;
    QList<QPair<int, SketchShape>> shapes_;
    QList<QPair<int, SketchMarker>> markers_;
};

class MoveCommand : public QUndoCommand {
public:
    MoveCommand(SketchModel* m, QList<int> ids, QPointF delta) : m_(m), ids_(std::move(ids)), d_(delta) {
        setText(QCoreApplication::translate("delta::ui::SketchModel", "Move"));
    }
    void redo() override {
        for (int id : ids_)
            m_->translateRaw(id, d_);
    }
    void undo() override {
        for (int id : ids_)
            m_->translateRaw(id, -d_);
    }

private:
    SketchModel* m_;
    QList<int> ids_;
    QPointF d_;
};

class HeightsCommand : public QUndoCommand {
public:
    HeightsCommand(SketchModel* m, SketchHeights h) : m_(m), before_(m->heights()), after_(h) {
        setText(QCoreApplication::translate("delta::ui::SketchModel", "Change heights"));
    }
    void redo() override { m_->setHeightsRaw(after_); }
    void undo() override { m_->setHeightsRaw(before_); }

private:
    SketchModel* m_;
    SketchHeights before_, after_;
};

} // namespace

SketchModel::SketchModel(QObject* parent) : QObject(parent) {
    options_.penDownZMm = heights_.penDownZMm;
    options_.penUpZMm = heights_.penUpZMm;
}

DrawingOptions SketchModel::drawingOptions() const {
    DrawingOptions o = options_;
    o.penDownZMm = heights_.penDownZMm;
    o.penUpZMm = heights_.penUpZMm;
    return o;
}

void SketchModel::setDocument(const std::string& name, const DrawingOptions& options) {
    documentName_ = name;
    options_ = options;
}

const SketchShape* SketchModel::shape(int id) const {
    const int i = indexOfShape(id);
    return i < 0 ? nullptr : &shapes_[i];
}

const SketchMarker* SketchModel::marker(int id) const {
    const int i = indexOfMarker(id);
    return i < 0 ? nullptr : &markers_[i];
}

int SketchModel::indexOfShape(int id) const {
    for (int i = 0; i < shapes_.size(); ++i)
        if (shapes_[i].id == id)
            return i;
    return -1;
}

int SketchModel::indexOfMarker(int id) const {
    for (int i = 0; i < markers_.size(); ++i)
        if (markers_[i].id == id)
            return i;
    return -1;
}

int SketchModel::addShape(SketchShape shape) {
    shape.id = nextId_++;
    const int id = shape.id;
    undo_.push(new AddShapeCommand(this, std::move(shape)));
    return id;
}

int SketchModel::addMarker(MarkerKind kind, QPointF position, std::optional<double> zMm) {
    const SketchMarker m{nextId_++, kind, position, zMm.value_or(heights_.penDownZMm)};
    undo_.push(new AddMarkerCommand(this, m));
    return m.id;
}

void SketchModel::removeItems(const QList<int>& ids) {
    auto* cmd = new RemoveCommand(this, ids);
    if (cmd->empty()) {
        delete cmd;
        return;
    }
    undo_.push(cmd);
}

void SketchModel::moveItems(const QList<int>& ids, QPointF deltaMm) {
    if (ids.isEmpty() || deltaMm.isNull())
        return;
    undo_.push(new MoveCommand(this, ids, deltaMm));
}

void SketchModel::setHeights(const SketchHeights& heights) {
    if (heights == heights_)
        return;
    undo_.push(new HeightsCommand(this, heights));
}

void SketchModel::clear() {
    QList<int> ids;
    for (const auto& s : shapes_)
        ids << s.id;
    for (const auto& m : markers_)
        ids << m.id;
    if (ids.isEmpty())
        return;
    undo_.beginMacro(QCoreApplication::translate("delta::ui::SketchModel", "Clear sketch"));
    removeItems(ids);
    undo_.endMacro();
}

void SketchModel::reset(const QList<SketchShape>& shapes, const QList<SketchMarker>& markers,
                        const SketchHeights& heights) {
    undo_.clear();
    shapes_.clear();
    markers_.clear();
    nextId_ = 1;
    for (SketchShape s : shapes) {
        s.id = nextId_++;
        shapes_.append(s);
    }
    for (SketchMarker m : markers) {
        m.id = nextId_++;
        markers_.append(m);
    }
    heights_ = heights;
    emit heightsChanged(heights_);
    emit changed();
}

void SketchModel::insertShapeRaw(const SketchShape& s, int index) {
    if (index < 0 || index > shapes_.size())
        index = int(shapes_.size());
    shapes_.insert(index, s);
    emit changed();
}

void SketchModel::insertMarkerRaw(const SketchMarker& m, int index) {
    if (index < 0 || index > markers_.size())
        index = int(markers_.size());
    markers_.insert(index, m);
    emit changed();
}

void SketchModel::removeRaw(int id) {
    if (const int i = indexOfShape(id); i >= 0)
        shapes_.removeAt(i);
    else if (const int j = indexOfMarker(id); j >= 0)
        markers_.removeAt(j);
    else
        return;
    emit changed();
}

void SketchModel::translateRaw(int id, QPointF d) {
    if (const int i = indexOfShape(id); i >= 0) {
        for (QPointF& p : shapes_[i].points)
            p += d;
    } else if (const int j = indexOfMarker(id); j >= 0) {
        markers_[j].position += d;
    } else {
        return;
    }
    emit changed();
}

void SketchModel::setHeightsRaw(const SketchHeights& heights) {
    heights_ = heights;
    emit heightsChanged(heights_);
    emit changed();
}

} // namespace delta::ui
