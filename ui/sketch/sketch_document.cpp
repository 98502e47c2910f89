// Sketch document bridge: converts SketchModel to core's Sketch / PickPlaceJob and back, and asks
// core for G-code and the workspace.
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

#include <cmath>

namespace delta::ui {

namespace {

QString tr(const char* text) {
    return QCoreApplication::translate("delta::ui::SketchDocument", text);
}

Eigen::Vector2d toEigen(QPointF p) {
    return {p.x(), p.y()};
}
QPointF toQt(const Eigen::Vector2d& p) {
    return {p.x(), p.y()};
}

delta::Sketch toCoreSketch(const SketchModel& model) {
    delta::Sketch s;
    s.name = model.documentName();
    s.drawing = model.drawingOptions();
    for (const SketchShape& shape : model.shapes()) {
        switch (shape.kind) {
        case ShapeKind::Polyline:
        case ShapeKind::Freehand: {
            SketchPolyline p;
            for (QPointF q : shape.points)
                p.points.push_back(toEigen(q));
            p.closed = shape.closed;
            s.shapes.emplace_back(p);
            break;
        }
        case ShapeKind::Line:
            s.shapes.emplace_back(SketchLine{toEigen(shape.points.value(0)), toEigen(shape.points.value(1))});
            break;
        case ShapeKind::Rectangle: {
            const QPointF a = shape.points.value(0), b = shape.points.value(1);
            SketchRect r;
            r.corner = {std::min(a.x(), b.x()), std::min(a.y(), b.y())};
            r.widthMm = std::abs(b.x() - a.x());
            r.heightMm = std::abs(b.y() - a.y());
            s.shapes.emplace_back(r);
            break;
        }
        case ShapeKind::Circle: {
            const QPointF c = shape.points.value(0), d = shape.points.value(1) - c;
            s.shapes.emplace_back(SketchCircle{toEigen(c), std::hypot(d.x(), d.y())});
            break;
        }
        }
    }
    return s;
}

QList<SketchShape> fromCoreShapes(const delta::Sketch& sketch) {
    QList<SketchShape> out;
    for (const delta::SketchShape& shape : sketch.shapes) {
        SketchShape s;
        if (const auto* p = std::get_if<SketchPolyline>(&shape)) {
            s.kind = ShapeKind::Polyline;
            for (const auto& q : p->points)
                s.points << toQt(q);
            s.closed = p->closed;
        } else if (const auto* l = std::get_if<SketchLine>(&shape)) {
            s.kind = ShapeKind::Line;
            s.points = {toQt(l->from), toQt(l->to)};
        } else if (const auto* r = std::get_if<SketchRect>(&shape)) {
            s.kind = ShapeKind::Rectangle;
            s.points = {toQt(r->corner), toQt(r->corner + Eigen::Vector2d(r->widthMm, r->heightMm))};
        } else if (const auto* c = std::get_if<SketchCircle>(&shape)) {
            s.kind = ShapeKind::Circle;
            s.points = {toQt(c->centre), toQt(c->centre + Eigen::Vector2d(c->radiusMm, 0))};
        } else if (const auto* a = std::get_if<SketchArc>(&shape)) {
            // The canvas edits arcs as the polyline of their chords (core's tolerance).
            s.kind = ShapeKind::Polyline;
            const int n = arcSegments(a->radiusMm, std::abs(a->sweepRad), sketch.drawing.toleranceMm);
            for (int i = 0; i <= n; ++i) {
                const double t = a->startRad + a->sweepRad * i / n;
                s.points << toQt(a->centre + a->radiusMm * Eigen::Vector2d(std::cos(t), std::sin(t)));
            }
        }
        out << s;
    }
    return out;
}

QString joined(const std::vector<std::string>& errors) {
    QStringList lines;
    for (const auto& e : errors)
        lines << QString::fromStdString(e);
    return lines.join(QLatin1Char('\n'));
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
    job.name = model.documentName();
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
        const Sketch& s = *load.sketch;
        model.reset(fromCoreShapes(s), {}, {s.drawing.penDownZMm, s.drawing.penUpZMm});
        model.setDocument(s.name, s.drawing);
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
        const double z = pp.job->items.front().pickMm.z();
        model.reset({}, markers, {z, z + pp.job->options.approachHeightMm});
        DrawingOptions o = model.drawingOptions();
        model.setDocument(pp.job->name, o);
        return true;
    }
    *error = joined(load.errors);
    return false;
}

bool writeSketchFile(const SketchModel& model, const QString& path, QString* error) {
    if (!model.markers().isEmpty() && !model.shapes().isEmpty()) {
        *error = tr("A sketch file holds either a drawing or pick-and-place markers: remove the "
                    "strokes or the markers first.");
        return false;
    }
    std::string result;
    if (!model.markers().isEmpty()) {
        PickPlaceJob job;
        job.name = model.documentName();
        QString why;
        if (!fillPickPlace(model, job, &why)) {
            *error = why;
            return false;
        }
        result = savePickPlaceFile(job, path.toStdString());
    } else {
        result = saveSketchFile(toCoreSketch(model), path.toStdString());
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
    const QList<SketchShape> shapes = fromCoreShapes(*imported.sketch);
    if (shapes.isEmpty()) {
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
    if (model.shapes().isEmpty() && model.markers().isEmpty()) {
        out.errors << tr("The sketch is empty: draw strokes, or place pick and place markers.");
        return out;
    }
    const SketchHeights h = model.heights();
    if (h.penUpZMm <= h.penDownZMm) {
        out.errors << tr("Pen up Z (%1 mm) must be above pen down Z (%2 mm).").arg(h.penUpZMm).arg(h.penDownZMm);
        return out;
    }
    if (!model.shapes().isEmpty() && !model.markers().isEmpty()) {
        out.errors << tr("A job either draws or picks and places: remove the strokes or the markers.");
        return out;
    }
    if (!model.shapes().isEmpty()) {
        program = generateDrawing(toCoreSketch(model), home, home).program;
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
            poly << toQt(v);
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
