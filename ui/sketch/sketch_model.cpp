// SketchModel: shape storage and the QUndoCommands that edit it.
#include "ui/sketch/sketch_model.h"

#include <QCoreApplication>

#include <algorithm>

namespace delta::ui {

QPolygonF outlineOf(const SketchShape& shape, double toleranceMm) {
    QPolygonF poly;
    for (const Eigen::Vector2d& p : flatten(shape, toleranceMm))
        poly << toPoint(p);
    return poly;
}

namespace {

class AddShapeCommand : public QUndoCommand {
public:
    AddShapeCommand(SketchModel* m, int id, SketchShape s) : m_(m), id_(id), s_(std::move(s)) {
        setText(QCoreApplication::translate("delta::ui::SketchModel", "Add shape"));
    }
    void redo() override { m_->insertShapeRaw(id_, s_); }
    void undo() override { m_->removeRaw(id_); }

private:
    SketchModel* m_;
    int id_;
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
                shapes_.append({i, id, m->shapes()[std::size_t(i)]});
            if (const int i = m->indexOfMarker(id); i >= 0)
                markers_.append({i, m->markers()[i]});
        }
        std::sort(shapes_.begin(), shapes_.end(), [](auto& a, auto& b) { return a.index < b.index; });
        std::sort(markers_.begin(), markers_.end(), [](auto& a, auto& b) { return a.first < b.first; });
    }
    void redo() override {
        for (const auto& s : shapes_)
            m_->removeRaw(s.id);
        for (const auto& s : markers_)
            m_->removeRaw(s.second.id);
    }
    void undo() override {
        for (const auto& s : shapes_)
            m_->insertShapeRaw(s.id, s.shape, s.index);
        for (const auto& s : markers_)
            m_->insertMarkerRaw(s.second, s.first);
    }
    bool empty() const { return shapes_.isEmpty() && markers_.isEmpty(); }

private:
    struct RemovedShape {
        int index;
        int id;
        SketchShape shape;
    };
    SketchModel* m_;
    QList<RemovedShape> shapes_;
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
    const SketchHeights heights;
    sketch_.drawing.penDownZMm = heights.penDownZMm;
    sketch_.drawing.penUpZMm = heights.penUpZMm;
}

const SketchShape* SketchModel::shape(int id) const {
    const int i = indexOfShape(id);
    return i < 0 ? nullptr : &sketch_.shapes[std::size_t(i)];
}

const SketchMarker* SketchModel::marker(int id) const {
    const int i = indexOfMarker(id);
    return i < 0 ? nullptr : &markers_[i];
}

int SketchModel::indexOfShape(int id) const {
    return int(shapeIds_.indexOf(id));
}

int SketchModel::indexOfMarker(int id) const {
    for (int i = 0; i < markers_.size(); ++i)
        if (markers_[i].id == id)
            return i;
    return -1;
}

int SketchModel::addShape(SketchShape shape) {
    const int id = nextId_++;
    undo_.push(new AddShapeCommand(this, id, std::move(shape)));
    return id;
}

int SketchModel::addMarker(MarkerKind kind, QPointF position, std::optional<double> zMm) {
    const SketchMarker m{nextId_++, kind, position, zMm.value_or(sketch_.drawing.penDownZMm)};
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
    if (heights == this->heights())
        return;
    undo_.push(new HeightsCommand(this, heights));
}

void SketchModel::clear() {
    QList<int> ids = shapeIds_;
    for (const auto& m : markers_)
        ids << m.id;
    if (ids.isEmpty())
        return;
    undo_.beginMacro(QCoreApplication::translate("delta::ui::SketchModel", "Clear sketch"));
    removeItems(ids);
    undo_.endMacro();
}

void SketchModel::reset(Sketch sketch, const QList<SketchMarker>& markers) {
    undo_.clear();
    sketch_ = std::move(sketch);
    shapeIds_.clear();
    markers_.clear();
    nextId_ = 1;
    for (std::size_t i = 0; i < sketch_.shapes.size(); ++i)
        shapeIds_ << nextId_++;
    for (SketchMarker m : markers) {
        m.id = nextId_++;
        markers_.append(m);
    }
    emit heightsChanged(heights());
    emit changed();
}

void SketchModel::insertShapeRaw(int id, const SketchShape& s, int index) {
    if (index < 0 || index > shapeIds_.size())
        index = int(shapeIds_.size());
    sketch_.shapes.insert(sketch_.shapes.begin() + index, s);
    shapeIds_.insert(index, id);
    emit changed();
}

void SketchModel::insertMarkerRaw(const SketchMarker& m, int index) {
    if (index < 0 || index > markers_.size())
        index = int(markers_.size());
    markers_.insert(index, m);
    emit changed();
}

void SketchModel::removeRaw(int id) {
    if (const int i = indexOfShape(id); i >= 0) {
        sketch_.shapes.erase(sketch_.shapes.begin() + i);
        shapeIds_.removeAt(i);
    } else if (const int j = indexOfMarker(id); j >= 0) {
        markers_.removeAt(j);
    } else {
        return;
    }
    emit changed();
}

void SketchModel::translateRaw(int id, QPointF d) {
    if (const int i = indexOfShape(id); i >= 0) {
        translate(sketch_.shapes[std::size_t(i)], toMm(d));
    } else if (const int j = indexOfMarker(id); j >= 0) {
        markers_[j].position += d;
    } else {
        return;
    }
    emit changed();
}

void SketchModel::setHeightsRaw(const SketchHeights& heights) {
    sketch_.drawing.penDownZMm = heights.penDownZMm;
    sketch_.drawing.penUpZMm = heights.penUpZMm;
    emit heightsChanged(heights);
    emit changed();
}

} // namespace delta::ui
