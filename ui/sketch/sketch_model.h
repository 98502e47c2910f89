// SketchModel: the sketch being edited (core's Sketch document, pick/place markers) with an undo
// stack; the canvas only displays it.
#pragma once

#include "core/program/sketch.h"

#include <QList>
#include <QObject>
#include <QPointF>
#include <QPolygonF>
#include <QUndoStack>

#include <optional>

namespace delta::ui {

// Bed-frame points [mm] between the canvas (Qt) and core's shapes (Eigen).
inline Eigen::Vector2d toMm(QPointF p) {
    return {p.x(), p.y()};
}
inline QPointF toPoint(const Eigen::Vector2d& p) {
    return {p.x(), p.y()};
}
// The path the pen follows along `shape` (core's flattening), for display.
QPolygonF outlineOf(const SketchShape& shape, double toleranceMm = DrawingOptions{}.toleranceMm);

enum class MarkerKind { Pick, Place };

struct SketchMarker {
    int id = 0;
    MarkerKind kind = MarkerKind::Pick;
    QPointF position;
    double zMm = 0; // height of the grip point (objects may be stacked)
    bool operator==(const SketchMarker&) const = default;
};

// Heights of the drawing and pick-and-place moves [mm] (the sketch's pen heights).
struct SketchHeights {
    double penDownZMm = 100; // the drawing surface
    double penUpZMm = 110;   // travel between strokes
    bool operator==(const SketchHeights&) const = default;
};

class SketchModel : public QObject {
    Q_OBJECT
public:
    explicit SketchModel(QObject* parent = nullptr);

    // The drawing as core's document: name, shapes in order, drawing options (feeds, tolerances
    // and the pen heights of heights()), kept as loaded so that a save keeps them.
    const Sketch& sketch() const { return sketch_; }
    const std::vector<SketchShape>& shapes() const { return sketch_.shapes; }
    // The id of each shape, in the order of shapes() (ids name shapes and markers for selection
    // and undo).
    const QList<int>& shapeIds() const { return shapeIds_; }
    const QList<SketchMarker>& markers() const { return markers_; }
    SketchHeights heights() const { return {sketch_.drawing.penDownZMm, sketch_.drawing.penUpZMm}; }
    const SketchShape* shape(int id) const;
    QUndoStack* undoStack() { return &undo_; }

    // Editing through undoable commands.
    int addShape(SketchShape shape); // returns the new id
    // A marker at the pen-down height unless zMm is given.
    int addMarker(MarkerKind kind, QPointF position, std::optional<double> zMm = std::nullopt);
    void removeItems(const QList<int>& ids); // shapes and markers
    void moveItems(const QList<int>& ids, QPointF deltaMm);
    void setHeights(const SketchHeights& heights);
    void clear();
    // Replaces everything (file open, new); not undoable, clears the undo stack. The heights are
    // the sketch's pen heights.
    void reset(Sketch sketch, const QList<SketchMarker>& markers = {});

    // Direct state changes used by the undo commands.
    void insertShapeRaw(int id, const SketchShape& s, int index = -1);
    void insertMarkerRaw(const SketchMarker& m, int index = -1);
    void removeRaw(int id);
    void translateRaw(int id, QPointF deltaMm);
    void setHeightsRaw(const SketchHeights& heights);
    int indexOfShape(int id) const;
    int indexOfMarker(int id) const;
    const SketchMarker* marker(int id) const;

signals:
    void changed();
    void heightsChanged(const delta::ui::SketchHeights& heights);

private:
    Sketch sketch_;
    QList<int> shapeIds_; // parallel to sketch_.shapes
    QList<SketchMarker> markers_;
    QUndoStack undo_;
    int nextId_ = 1;
};

} // namespace delta::ui
