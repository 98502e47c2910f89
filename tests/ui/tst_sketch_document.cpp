// Sketch document bridge: save/open round trip, the thesis example jobs, SVG import as one undo
// step, G-code generation and its refusals, the workspace outline.
#include "core/program/gcode_parser.h"
#include "core/program/program_validation.h"
#include "ui/sketch/sketch_document.h"
#include "ui/sketch/sketch_model.h"

#include <QFile>
#include <QTemporaryDir>
#include <QTest>

using namespace delta;
using namespace delta::ui;

class TstSketchDocument : public QObject {
    Q_OBJECT

private:
    static QString job(const char* name) {
        return QStringLiteral(DELTA_SOURCE_DIR "/resources/jobs/") + QLatin1String(name);
    }

    static void checkGcodeValid(const QString& gcode) {
        const RobotProfile profile = RobotProfile::thesisPrototype();
        const GcodeParse parse = parseGcode(gcode.toStdString(), gcodeOptionsFor(profile));
        QVERIFY2(parse.ok(), parse.errorText().c_str());
        const ProgramValidation v = validateProgram(parse.program, profile);
        QVERIFY2(v.ok(), v.text().c_str());
    }

private slots:
    void saveAndOpenRoundTrip() {
        SketchModel a;
        a.setHeights({12, 30});
        a.addShape(rectThrough({20, 10}, {-10, -5}));
        a.addShape(circleThrough({0, 0}, {15, 0}));
        a.addShape(SketchPolyline{{{0, 0}, {5, 5}, {10, 0}}, true});
        a.addShape(SketchLine{{-20, -20}, {20, 20}});
        QTemporaryDir dir;
        const QString path = dir.filePath(QStringLiteral("a.sketch.json"));
        QString error;
        QVERIFY2(writeSketchFile(a, path, &error), qPrintable(error));
        SketchModel b;
        QVERIFY2(loadSketchFile(b, path, &error), qPrintable(error));
        QCOMPARE(b.shapes().size(), 4);
        QCOMPARE(b.heights(), (SketchHeights{12, 30}));
        const auto* rect = std::get_if<SketchRect>(&b.shapes()[0]);
        QVERIFY(rect);
        QCOMPARE(toPoint(rect->corner), QPointF(-10, -5)); // normalised: lower-left corner first
        QCOMPARE(toPoint(rect->corner + Eigen::Vector2d(rect->widthMm, rect->heightMm)), QPointF(20, 10));
        QVERIFY(std::holds_alternative<SketchCircle>(b.shapes()[1]));
        QCOMPARE(std::get<SketchPolyline>(b.shapes()[2]).closed, true);
        QCOMPARE(outlineOf(b.shapes()[3]), outlineOf(a.shapes()[3]));
        QVERIFY(!b.undoStack()->canUndo());
    }

    void badFileNamesTheProblemAndChangesNothing() {
        QTemporaryDir dir;
        const QString path = dir.filePath(QStringLiteral("bad.json"));
        QFile f(path);
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("{\"format\": \"deltastudio-sketch\", \"version\": 1, \"shapes\": [{\"type\": "
                "\"circle\"}]}");
        f.close();
        SketchModel m;
        m.addShape(SketchLine{{0, 0}, {1, 1}});
        QString error;
        QVERIFY(!loadSketchFile(m, path, &error));
        QVERIFY2(error.contains(QLatin1String("bad.json")), qPrintable(error));
        QCOMPARE(m.shapes().size(), 1);
    }

    void thesisDrawingExampleGeneratesValidGcode() {
        SketchModel m;
        QString error;
        QVERIFY2(loadSketchFile(m, job("thesis-drawing.sketch.json"), &error), qPrintable(error));
        QCOMPARE(m.shapes().size(), 3);
        QCOMPARE(m.heights().penDownZMm, 0.0);
        const SketchGcode g = sketchToGcode(m, RobotProfile::thesisPrototype());
        QVERIFY2(g.errors.isEmpty(), qPrintable(g.errors.join(QLatin1Char('\n'))));
        QVERIFY(g.gcode.contains(QLatin1String("G28")));
        checkGcodeValid(g.gcode);
        QCOMPARE(exampleSketchPath().endsWith(QLatin1String("thesis-drawing.sketch.json")), true);
    }

    void thesisPickPlaceExampleKeepsItsHeights() {
        SketchModel m;
        QString error;
        QVERIFY2(loadSketchFile(m, job("thesis-pick-place.job.json"), &error), qPrintable(error));
        QCOMPARE(m.markers().size(), 6);
        QCOMPARE(m.markers()[3].kind, MarkerKind::Place);
        QCOMPARE(m.markers()[5].zMm, 50.0);
        const SketchGcode g = sketchToGcode(m, RobotProfile::thesisPrototype());
        QVERIFY2(g.errors.isEmpty(), qPrintable(g.errors.join(QLatin1Char('\n'))));
        QCOMPARE(g.gcode.count(QLatin1String("M280 P0 S100")), 3);
        checkGcodeValid(g.gcode);
    }

    void generationRefusals() {
        const RobotProfile profile = RobotProfile::thesisPrototype();
        SketchModel m;
        QVERIFY(!sketchToGcode(m, profile).errors.isEmpty()); // empty
        m.addMarker(MarkerKind::Pick, {10, 10});
        const SketchGcode unpaired = sketchToGcode(m, profile);
        QVERIFY(unpaired.errors.value(0).contains(QLatin1String("place")));
        m.addShape(SketchLine{{0, 0}, {1, 1}});
        QVERIFY(!sketchToGcode(m, profile).errors.isEmpty()); // both kinds
        m.setHeights({20, 10});
        QVERIFY(sketchToGcode(m, profile).errors.value(0).contains(QLatin1String("above")));
    }

    void svgImportIsOneUndoStep() {
        QTemporaryDir dir;
        const QString path = dir.filePath(QStringLiteral("d.svg"));
        QFile f(path);
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("<svg xmlns='http://www.w3.org/2000/svg' width='40mm' height='40mm' viewBox='0 0 "
                "40 40'>"
                "<rect x='5' y='5' width='30' height='30'/><circle cx='20' cy='20' r='10'/>"
                "<path d='M 5 5 L 35 35'/></svg>");
        f.close();
        SketchModel m;
        QString error;
        QVERIFY2(importSvgFile(m, path, &error), qPrintable(error));
        QCOMPARE(m.shapes().size(), 3);
        m.undoStack()->undo();
        QVERIFY(m.shapes().empty());
        m.undoStack()->redo();
        QCOMPARE(m.shapes().size(), 3);
        QVERIFY(!importSvgFile(m, dir.filePath(QStringLiteral("missing.svg")), &error));
        QVERIFY(!error.isEmpty());
    }

    void workspaceOutlineAtTheDrawingHeight() {
        const RobotProfile profile = RobotProfile::thesisPrototype();
        const QList<QPolygonF> region = workspaceRegionAt(profile, 100);
        QVERIFY(!region.isEmpty());
        bool centreInside = false;
        for (const QPolygonF& p : region)
            centreInside = centreInside || p.containsPoint({0, 0}, Qt::OddEvenFill);
        QVERIFY(centreInside);
        QVERIFY(pointReachable(profile, {0, 0}, 100));
        QVERIFY(!pointReachable(profile, {400, 0}, 100));
        QVERIFY(!pointReachable(profile, {0, 0}, -5));
    }
};

QTEST_MAIN(TstSketchDocument)
#include "tst_sketch_document.moc"
