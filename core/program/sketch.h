// Sketch documents: shapes on the bed (polylines, lines, rectangles, circles, arcs), flattening to strokes, versioned
// JSON.
#pragma once

#include "core/base/error.h"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace delta {

// Shapes in the bed frame [mm, rad]: the robot's XY plane, origin at the middle, +Y through column A.
struct SketchPolyline {
    std::vector<Eigen::Vector2d> points;
    bool closed = false;
};
struct SketchLine {
    Eigen::Vector2d from{0, 0}, to{0, 0};
};
struct SketchRect { // axis-aligned; drawn from `corner` counter-clockwise
    Eigen::Vector2d corner{0, 0};
    double widthMm = 0, heightMm = 0;
};
struct SketchCircle {
    Eigen::Vector2d centre{0, 0};
    double radiusMm = 0;
};
struct SketchArc { // from startRad, sweeping sweepRad (positive: counter-clockwise)
    Eigen::Vector2d centre{0, 0};
    double radiusMm = 0;
    double startRad = 0, sweepRad = 0;
};
using SketchShape = std::variant<SketchPolyline, SketchLine, SketchRect, SketchCircle, SketchArc>;

// The rectangle with opposite corners `a` and `b` (any two), its corner the lower left one.
SketchRect rectThrough(const Eigen::Vector2d& a, const Eigen::Vector2d& b);
// The circle around `centre` through `onCircle`.
SketchCircle circleThrough(const Eigen::Vector2d& centre, const Eigen::Vector2d& onCircle);
// The shape moved by `deltaMm`.
void translate(SketchShape& shape, const Eigen::Vector2d& deltaMm);

// What the drawing generator needs besides the shapes (stored with the sketch so a job file is complete).
struct DrawingOptions {
    double penDownZMm = 0;         // Z of the pen tip on the paper
    double penUpZMm = 15;          // Z for travel between strokes
    double drawFeedMmPerS = 20;    // along strokes
    double travelFeedMmPerS = 80;  // pen up, between strokes
    double penFeedMmPerS = 10;     // pen going down onto the paper
    double toleranceMm = 0.05;     // circles and arcs to chords
    double joinToleranceMm = 0.01; // a stroke starting this close to the last one's end keeps the pen down
    bool optimiseTravel = true;    // nearest neighbour, then 2-opt, strokes may be reversed
    bool homeFirst = true;         // start with G28
    bool operator==(const DrawingOptions&) const = default;
};

struct Sketch {
    static constexpr int kFormatVersion = 1;
    std::string name = "untitled";
    std::vector<SketchShape> shapes;
    DrawingOptions drawing;
};

// A polyline drawn without lifting the pen.
using Stroke = std::vector<Eigen::Vector2d>;

// Every shape as one stroke; curves become chords no further than `toleranceMm` from the curve.
// Closed shapes end on their first point. Shapes with fewer than two points are skipped.
std::vector<Stroke> flatten(const Sketch& sketch, double toleranceMm);
// One shape as its stroke (as above, but a shape with fewer than two points gives what it has).
Stroke flatten(const SketchShape& shape, double toleranceMm);
// Chord count for an arc of `radiusMm` sweeping `sweepRad` within `toleranceMm` (at least 1).
int arcSegments(double radiusMm, double sweepRad, double toleranceMm);

// Loading: the sketch, or every problem found (file, field or line and column, why:
// "s.json: shapes[2].radiusMm: must be positive").
struct SketchLoad {
    std::optional<Sketch> sketch;
    std::vector<Error> errors;
};
SketchLoad sketchFromJson(const std::string& text, const std::string& sourceName = "<text>");
SketchLoad loadSketchFile(const std::string& path);
std::string sketchToJson(const Sketch& sketch);
// Writes atomically (temporary file, then rename). Returns an error message, or empty on success.
std::string saveSketchFile(const Sketch& sketch, const std::string& path);

} // namespace delta
