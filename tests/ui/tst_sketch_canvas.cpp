// Sketch canvas: shapes drawn with synthetic mouse events land in the model in mm; undo/redo, move,
// delete, snap, workspace errors.
#include "ui/sketch/sketch_canvas.h"
#include "ui/sketch/sketch_model.h"

#include <QSignalSpy>
#include <QTest>
#include <QUndoStack>

using namespace delta;
using namespace delta::ui;

class TstSketchCanvas : public QObject {
    Q_OBJECT

private:
    SketchModel* model_ = nullptr;
    SketchCanvas* canvas_ = nullptr;

    void drag(QPointF fromMm, QPointF toMm) {
        const QPoint a = canvas_->toView(fromMm), b = canvas_->toView(toMm);
        QTest::mousePress(canvas_->viewport(), Qt::LeftButton, {}, a);
        for (int i = 1; i <= 8; ++i)
            QTest::mouseMove(canvas_->viewport(), a + (b - a) * i / 8);
        QTest::mouseRelease(canvas_->viewport(), Qt::LeftButton, {}, b);
    }
    void click(QPointF mm, Qt::KeyboardModifiers mods = {}) {
        QTest::mouseClick(canvas_->viewport(), Qt::LeftButton, mods, canvas_->toView(mm));
    }

private slots:
    void init() {
        model_ = new SketchModel;
        canvas_ = new SketchCanvas(model_);
        canvas_->resize(800, 600);
        canvas_->show();
        QVERIFY(QTest::qWaitForWindowExposed(canvas_));
        canvas_->centerOn(0, 0);
    }
    void cleanup() {
        delete canvas_;
        delete model_;
    }

    void rectangleToolAddsSnappedCorners() {
        canvas_->setTool(SketchCanvas::Tool::Rectangle);
        canvas_->setGridStepMm(10);
        drag({-41, -19}, {52, 28});
        QCOMPARE(model_->shapes().size(), 1);
        const SketchShape& s = model_->shapes().front();
        const auto* r = std::get_if<SketchRect>(&s);
        QVERIFY(r);
        QCOMPARE(toPoint(r->corner), QPointF(-40, -20));
        QCOMPARE(toPoint(r->corner + Eigen::Vector2d(r->widthMm, r->heightMm)), QPointF(50, 30));
        QCOMPARE(outlineOf(s).size(), 5);
    }

    void lineAndCircleTools() {
        canvas_->setTool(SketchCanvas::Tool::Line);
        drag({0, 0}, {30, 40});
        canvas_->setTool(SketchCanvas::Tool::Circle);
        drag({10, 10}, {30, 10});
        QCOMPARE(model_->shapes().size(), 2);
        QVERIFY(std::holds_alternative<SketchLine>(model_->shapes()[0]));
        const SketchShape& c = model_->shapes()[1];
        QVERIFY(std::holds_alternative<SketchCircle>(c));
        for (const QPointF& p : outlineOf(c))
            QVERIFY(std::abs(std::hypot(p.x() - 10, p.y() - 10) - 20) < 1e-9);
    }

    void polylineByClicksEndsWithDoubleClick() {
        canvas_->setTool(SketchCanvas::Tool::Polyline);
        click({0, 0});
        click({20, 0});
        click({20, 20});
        QTest::mouseDClick(canvas_->viewport(), Qt::LeftButton, {}, canvas_->toView({20, 20}));
        QCOMPARE(model_->shapes().size(), 1);
        QCOMPARE(outlineOf(model_->shapes()[0]), (QPolygonF{{0, 0}, {20, 0}, {20, 20}}));
    }

    void freehandKeepsRawPoints() {
        canvas_->setTool(SketchCanvas::Tool::Freehand);
        drag({0, 0}, {40, 0});
        QCOMPARE(model_->shapes().size(), 1);
        const auto* freehand = std::get_if<SketchPolyline>(&model_->shapes()[0]);
        QVERIFY(freehand);
        QVERIFY(freehand->points.size() >= 5);
        QVERIFY(!freehand->closed);
    }

    void undoRedo() {
        QSignalSpy changed(model_, &SketchModel::changed);
        canvas_->setTool(SketchCanvas::Tool::Line);
        drag({0, 0}, {10, 0});
        drag({0, 10}, {10, 10});
        QCOMPARE(model_->shapes().size(), 2);
        QUndoStack* undo = model_->undoStack();
        undo->undo();
        QCOMPARE(model_->shapes().size(), 1);
        undo->undo();
        QCOMPARE(model_->shapes().size(), 0);
        undo->redo();
        undo->redo();
        QCOMPARE(model_->shapes().size(), 2);
        QCOMPARE(toPoint(std::get<SketchLine>(model_->shapes()[1]).from), QPointF(0, 10));
        QVERIFY(changed.count() >= 6);
    }

    void selectMoveDeleteAndUndo() {
        canvas_->setTool(SketchCanvas::Tool::Line);
        drag({0, 0}, {50, 0});
        canvas_->setTool(SketchCanvas::Tool::Select);
        drag({20, 0}, {20, 30}); // grab the line in its middle and move it up 30 mm
        QCOMPARE(outlineOf(model_->shapes()[0]), (QPolygonF{{0, 30}, {50, 30}}));
        canvas_->selectIds({model_->shapeIds()[0]});
        canvas_->deleteSelection();
        QVERIFY(model_->shapes().empty());
        model_->undoStack()->undo(); // the delete
        model_->undoStack()->undo(); // the move
        QCOMPARE(outlineOf(model_->shapes()[0]), (QPolygonF{{0, 0}, {50, 0}}));
    }

    void markersAreNumbered() {
        canvas_->setTool(SketchCanvas::Tool::Pick);
        click({10, 10});
        canvas_->setTool(SketchCanvas::Tool::Place);
        click({-10, 20});
        QCOMPARE(model_->markers().size(), 2);
        QCOMPARE(model_->markers()[0].kind, MarkerKind::Pick);
        QCOMPARE(model_->markers()[1].position, QPointF(-10, 20));
    }

    void strokesOutsideTheWorkspaceAreErrors() {
        // A 100 mm square region: a line crossing its edge is flagged, one inside is not.
        canvas_->setWorkspace({QPolygonF({{-50, -50}, {50, -50}, {50, 50}, {-50, 50}})});
        canvas_->setTool(SketchCanvas::Tool::Line);
        drag({0, 0}, {30, 0});
        drag({0, 10}, {80, 10});
        QCOMPARE(canvas_->outsideIds(), QList<int>{model_->shapeIds()[1]});
        canvas_->setWorkspace({QPolygonF({{-100, -100}, {100, -100}, {100, 100}, {-100, 100}})});
        QVERIFY(canvas_->outsideIds().isEmpty());
    }
};

QTEST_MAIN(TstSketchCanvas)
#include "tst_sketch_canvas.moc"
