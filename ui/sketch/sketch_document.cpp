// Sketch document bridge: SketchModel's core Sketch to and from files, its markers to and from
// core's PickPlaceJob, and core's G-code and workspace for it.
#include "ui/sketch/sketch_document.h"

#include "core/kinematics/kinematics.h"
#include "core/kinematics/workspace.h"
#include "core/program/gcode_writer.h"
#include "core/program/generator.h"
#include "core/program/program_validation.h"
#include "core/program/sketch.h"
#include "core/program/svg_import.h"

#include <QCoreApplication>
#include <QDir>
#include <QFileInfo>

namespace delta::ui {

namespace {

QString tr(const char* text) {
    return QCoreApplication::translate("delta::ui::SketchDocument", text);
}

QString joined(const std::vector<Error>& errors) {
    return QString::fromStdString(formatErrors(errors));
}

// The n-th pick marker goes to the n-th place marker; the approach is the pen-up height above each.
bool fillPickPlace(const SketchModel& model, PickPlaceJob& job, QString* error) {
    QList<SketchMarker> picks, places;
    for (const SketchMarker& m : model.markers())
        (m.kind == MarkerKind::Pick ? picks : places) << m;
    if (picks.size() != places.size()) {
        *error =
            tr("Every pick marker needs a place marker (%1 picks, %2 places).").arg(picks.size()).arg(places.size());
        return false;
    }
    const SketchHeights h = model.heights();
    job.name = model.sketch().name;
    job.options.approachHeightMm = h.penUpZMm - h.penDownZMm;
    for (qsizetype i = 0; i < picks.size(); ++i)
        job.items.push_back({{picks[i].position.x(), picks[i].position.y(), picks[i].zMm},
                             {places[i].position.x(), places[i].position.y(), places[i].zMm},
                             tr("object %1").arg(i + 1).toStdString()});
    return true;
}

} // namespace

bool loadSketchFile(SketchModel& model, const QString& path, QString* error) {
    const SketchLoad load = delta::loadSketchFile(path.toStdString());
    if (load.sketch) {
        model.reset(*load.sketch);
        return true;
    }
    // Not a drawing: maybe a pick-and-place job.
    const PickPlaceLoad pp = loadPickPlaceFile(path.toStdString());
    if (pp.job && !pp.job->items.empty()) {
        QList<SketchMarker> markers;
        for (const PickPlaceItem& item : pp.job->items)
            markers << SketchMarker{0, MarkerKind::Pick, {item.pickMm.x(), item.pickMm.y()}, item.pickMm.z()};
        for (const PickPlaceItem& item : pp.job->items)
            markers << SketchMarker{0, MarkerKind::Place, {item.placeMm.x(), item.placeMm.y()}, item.placeMm.z()};
        Sketch s;
        s.name = pp.job->name;
        s.drawing = model.sketch().drawing;
        s.drawing.penDownZMm = pp.job->items.front().pickMm.z();
        s.drawing.penUpZMm = s.drawing.penDownZMm + pp.job->options.approachHeightMm;
        model.reset(std::move(s), markers);
        return true;
    }
    *error = joined(load.errors);
    return false;
}

bool writeSketchFile(const SketchModel& model, const QString& path, QString* error) {
    if (!model.markers().isEmpty() && !model.shapes().empty()) {
        *error = tr("A sketch file holds either a drawing or pick-and-place markers: remove the "
                    "strokes or the markers first.");
        return false;
    }
    std::string result;
    if (!model.markers().isEmpty()) {
        PickPlaceJob job;
        QString why;
        if (!fillPickPlace(model, job, &why)) {
            *error = why;
            return false;
        }
        result = savePickPlaceFile(job, path.toStdString());
    } else {
        result = saveSketchFile(model.sketch(), path.toStdString());
    }
    if (!result.empty()) {
        *error = QString::fromStdString(result);
        return false;
    }
    return true;
}

bool importSvgFile(SketchModel& model, const QString& path, QString* error) {
    SvgImportOptions options;
    options.centre = true; // a drawing made elsewhere lands in the middle of the bed
    const SvgImport imported = delta::importSvgFile(path.toStdString(), options);
    if (!imported.sketch) {
        *error = joined(imported.errors);
        return false;
    }
    const std::vector<SketchShape>& shapes = imported.sketch->shapes;
    if (shapes.empty()) {
        *error = tr("%1: nothing to draw in this SVG file.").arg(path);
        return false;
    }
    model.undoStack()->beginMacro(tr("Import SVG"));
    for (const SketchShape& s : shapes)
        model.addShape(s);
    model.undoStack()->endMacro();
    return true;
}

SketchGcode sketchToGcode(const SketchModel& model, const RobotProfile& profile) {
    SketchGcode out;
    const Eigen::Vector3d home = homePositionMm(profile);
    Program program;
    if (model.shapes().empty() && model.markers().isEmpty()) {
        out.errors << tr("The sketch is empty: draw strokes, or place pick and place markers.");
        return out;
    }
    const SketchHeights h = model.heights();
    if (h.penUpZMm <= h.penDownZMm) {
        out.errors << tr("Pen up Z (%1 mm) must be above pen down Z (%2 mm).").arg(h.penUpZMm).arg(h.penDownZMm);
        return out;
    }
    if (!model.shapes().empty() && !model.markers().isEmpty()) {
        out.errors << tr("A job either draws or picks and places: remove the strokes or the markers.");
        return out;
    }
    if (!model.shapes().empty()) {
        program = generateDrawing(model.sketch(), home, home).program;
    } else {
        PickPlaceJob job;
        QString why;
        if (!fillPickPlace(model, job, &why)) {
            out.errors << why;
            return out;
        }
        program = generatePickPlace(job, home, home);
    }
    // Without the writer's G21 header: our firmware (docs/protocol.md) knows millimetres only
    // and refuses G21; G90 is stated because a job must not depend on an earlier G91.
    GcodeWriteOptions write;
    write.header = false;
    out.gcode = QStringLiteral("G90\n") + QString::fromStdString(toGcode(program, write));
    return out;
}

QList<QPolygonF> workspaceRegionAt(const RobotProfile& profile, double zMm) {
    QList<QPolygonF> out;
    const XYRegion region = workspaceSlice(profile, zMm, 2.0);
    for (const Polygon& p : region.polygons) {
        QPolygonF poly;
        for (const auto& v : p.vertices)
            poly << toPoint(v);
        out << poly;
    }
    return out;
}

bool pointReachable(const RobotProfile& profile, QPointF xyMm, double zMm) {
    return checkPose(profile, {xyMm.x(), xyMm.y(), zMm}).ok();
}

QString exampleSketchPath() {
    const QStringList dirs = {QCoreApplication::applicationDirPath() + QStringLiteral("/../share/deltastudio/jobs"),
                              QStringLiteral(DELTA_RESOURCE_DIR "/jobs")};
    for (const QString& d : dirs) {
        const QStringList found = QDir(d).entryList(
            {QStringLiteral("*drawing*.json"), QStringLiteral("*drawing*.dsketch")}, QDir::Files, QDir::Name);
        if (!found.isEmpty())
            return QDir(d).filePath(found.front());
    }
    return {};
}

} // namespace delta::ui
