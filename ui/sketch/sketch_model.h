// SketchModel: the sketch being edited (shapes, pick/place markers, heights) with an undo stack;
// the canvas only displays it.
#pragma once

#include "core/program/sketch.h"

#include <QList>
#include <QObject>
#include <QPointF>
#include <QPolygonF>
#include <QUndoStack>

#include <optional>

namespace delta::ui {

enum class ShapeKind { Polyline, Freehand, Line, Rectangle, Circle };

// One drawn shape in the robot's XY frame [mm]. Polyline/Freehand/Line: the points in order;
// Rectangle: two opposite corners; Circle: centre and a point on the circle.
struct SketchShape {
    int id = 0;
    ShapeKind kind = ShapeKind::Polyline;
    QList<QPointF> points;
    bool closed = false; // polylines: back to the first point

    // The path the pen follows, as a polyline (circles with `segments` chords).
    QPolygonF outline(int segments = 72) const;
    bool operator==(const SketchShape&) const = default;
};

enum class MarkerKind { Pick, Place };

struct SketchMarker {
    int id = 0;
    MarkerKind kind = MarkerKind::Pick;
    QPointF position;
    double zMm = 0; // height of the grip point (objects may be stacked)
    bool operator==(const SketchMarker&) const = default;
};

// Heights of the drawing and pick-and-place moves [mm].
struct SketchHeights {
    double penDownZMm = 100; // the drawing surface
    double penUpZMm = 110;   // travel between strokes
    bool operator==(const SketchHeights&) const = default;
};

class SketchModel : public QObject {
    Q_OBJECT
public:
    explicit SketchModel(QObject* parent = nullptr);

    const QList<SketchShape>& shapes() const { return shapes_; }
    const QList<SketchMarker>& markers() const { return markers_; }
    const SketchHeights& heights() const { return heights_; }
    const SketchShape* shape(int id) const;
    // The rest of the document (name, feeds, tolerances) kept as loaded so that a save keeps it;
    // the pen heights in it are those of heights().
    const std::string& documentName() const { return documentName_; }
    DrawingOptions drawingOptions() const;
    QUndoStack* undoStack() { return &undo_; }

    // Editing through undoable commands.
    int addShape(SketchShape shape); // returns the new id
    // A marker at the pen-down height unless zMm is given.
    int addMarker(MarkerKind kind, QPointF position, std::optional<double> zMm = std::nullopt);
    void removeItems(const QList<int>& ids); // shapes and markers
    void moveItems(const QList<int>& ids, QPointF deltaMm);
    void setHeights(const SketchHeights& heights);
    void clear();
    // Replaces everything (file open, import); not undoable, clears the undo stack.
    void reset(const QList<SketchShape>& shapes, const QList<SketchMarker>& markers, const SketchHeights& heights);
    void setDocument(const std::string& name, const DrawingOptions& options);

    // Direct state changes used by the undo commands.
    void insertShapeRaw(const SketchShape& s, int index = -1);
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
    QList<SketchShape> shapes_;
    QList<SketchMarker> markers_;
    SketchHeights heights_;
    std::string documentName_ = "untitled";
    DrawingOptions options_;
    QUndoStack undo_;
    int nextId_ = 1;
};

} // namespace delta::ui
