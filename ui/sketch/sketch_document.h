// Sketch document bridge: SketchModel to and from files (core's sketch and pick-and-place documents,
// SVG import) and to G-code via core's generator.
#pragma once

#include "core/profile/robot_profile.h"
#include "ui/sketch/sketch_model.h"

#include <QList>
#include <QPolygonF>
#include <QString>
#include <QStringList>

namespace delta::ui {

// Loads a sketch file into the model (replacing it); false with the reason (file, line, field) and
// the model unchanged on any problem.
bool loadSketchFile(SketchModel& model, const QString& path, QString* error);
bool writeSketchFile(const SketchModel& model, const QString& path, QString* error);
// Adds the paths of an SVG file to the sketch as one undoable step.
bool importSvgFile(SketchModel& model, const QString& path, QString* error);

struct SketchGcode {
    QString gcode;
    QStringList errors; // why the sketch cannot become a job (empty: fine)
};
// The job for the sketch: drawing strokes with pen up/down, or pick-and-place for the markers.
SketchGcode sketchToGcode(const SketchModel& model, const RobotProfile& profile);

// The effective XY region of the workspace at height z (core's workspace), as closed polygons,
// and the reachability of one point at that height (core's check).
QList<QPolygonF> workspaceRegionAt(const RobotProfile& profile, double zMm);
bool pointReachable(const RobotProfile& profile, QPointF xyMm, double zMm);

// The thesis drawing example shipped in resources/jobs (installed or in the source tree); empty if
// absent.
QString exampleSketchPath();

} // namespace delta::ui
