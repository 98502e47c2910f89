// Tests of the Qt 6 ↔ VTK bridge widget under Xvfb: it renders, follows resizes, orbits/pans/zooms, with no GL errors.
#include "ui/view3d/vtk_widget.h"
#include "ui/view3d/workspace_scene.h"

#include "core/program/program.h"

#include <QtTest>

#include <utility>
#include <vector>

// LeakSanitizer: Mesa/VTK's GLX set-up (XGetVisualInfo, once per window) and D-Bus keep memory
// until exit; not ours.
extern "C" const char* __lsan_default_suppressions() {
    return "leak:XGetVisualInfo\nleak:libdbus-1.so\n";
}

using delta::ui::VtkWidget;
using delta::ui::WorkspaceScene;
namespace colors = delta::ui::sceneColors;

class TstView3dWidget : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void rendersIntoNativeWindow();
    void followsResize();
    void mouseOrbitPanZoom();
    void orbitKeepsZUpAndAvoidsThePole();
    void decimatedPathWhileTheMouseMovesTheCamera();
};

namespace {
bool near(QRgb c, const delta::ui::Rgb& want, int tol = 4) {
    return std::abs(qRed(c) - want[0]) <= tol && std::abs(qGreen(c) - want[1]) <= tol &&
           std::abs(qBlue(c) - want[2]) <= tol;
}
double dist(const std::array<double, 3>& a, const std::array<double, 3>& b) {
    return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}
// Pixels in the image that differ from the background colour.
int nonBackground(const QImage& img) {
    int n = 0;
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x)
            n += near(img.pixel(x, y), colors::background, 2) ? 0 : 1;
    return n;
}
} // namespace

void TstView3dWidget::initTestCase() {
    QCOMPARE(QGuiApplication::platformName(), QStringLiteral("xcb"));
}

void TstView3dWidget::rendersIntoNativeWindow() {
    VtkWidget w;
    QVERIFY(w.isRendering());
    WorkspaceScene scene(w.renderer(), delta::RobotProfile::thesisPrototype());
    w.resize(400, 300);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QTRY_VERIFY(w.frameCount() > 0); // paintEvent rendered through VTK
    const QImage img = w.grabFrame();
    QCOMPARE(img.size(), QSize(400, 300));
    QVERIFY(near(img.pixel(2, 2), colors::background));
    QVERIFY(nonBackground(img) > 400 * 300 / 10); // the robot covers a good part of the view
    QCOMPARE(w.glErrorCount(), 0);
    QCOMPARE(VtkWidget::vtkMessageCount(), 0);
}

void TstView3dWidget::followsResize() {
    VtkWidget w;
    WorkspaceScene scene(w.renderer(), delta::RobotProfile::thesisPrototype());
    w.resize(300, 200);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    const QImage small = w.grabFrame();
    QCOMPARE(small.size(), QSize(300, 200));
    w.resize(640, 480);
    QTRY_COMPARE(w.width(), 640);
    const QImage big = w.grabFrame();
    QCOMPARE(big.size(), QSize(640, 480));
    QVERIFY(near(big.pixel(637, 477), colors::background));
    // The scene scales with the window: more pixels covered.
    QVERIFY(nonBackground(big) > 3 * nonBackground(small));
    QCOMPARE(w.glErrorCount(), 0);
    QCOMPARE(VtkWidget::vtkMessageCount(), 0);
}

void TstView3dWidget::mouseOrbitPanZoom() {
    VtkWidget w;
    WorkspaceScene scene(w.renderer(), delta::RobotProfile::thesisPrototype());
    w.resize(400, 300);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    scene.setView(WorkspaceScene::View::Front);
    const VtkWidget::Camera c0 = w.camera();
    const QImage before = w.grabFrame();

    // Orbit: a horizontal left-button drag turns the camera about the focal point at the same distance.
    QTest::mousePress(&w, Qt::LeftButton, {}, QPoint(100, 150));
    QTest::mouseMove(&w, QPoint(175, 150));
    QTest::mouseRelease(&w, Qt::LeftButton, {}, QPoint(175, 150));
    const VtkWidget::Camera c1 = w.camera();
    QVERIFY(dist(c1.position, c0.position) > 0.3 * c0.distance);
    QVERIFY(std::abs(c1.distance - c0.distance) < 1e-6 * c0.distance);
    QVERIFY(dist(c1.focalPoint, c0.focalPoint) < 1e-9);
    QVERIFY(std::abs(c1.position[2] - c0.position[2]) < 1e-6); // a horizontal drag keeps the height
    const QImage orbited = w.grabFrame();
    QVERIFY(orbited != before);

    // Pan: the middle button moves focal point and camera together.
    QTest::mousePress(&w, Qt::MiddleButton, {}, QPoint(200, 150));
    QTest::mouseMove(&w, QPoint(200, 100));
    QTest::mouseRelease(&w, Qt::MiddleButton, {}, QPoint(200, 100));
    const VtkWidget::Camera c2 = w.camera();
    QVERIFY(c2.focalPoint[2] - c1.focalPoint[2] < -10.0); // dragging up moves the view down on the scene
    QVERIFY(std::abs(c2.distance - c0.distance) < 1e-6 * c0.distance);

    // Zoom: two wheel notches towards the user move closer by 1.1².
    QWheelEvent wheel(QPointF(200, 150), w.mapToGlobal(QPointF(200, 150)), QPoint(), QPoint(0, 240), Qt::NoButton,
                      Qt::NoModifier, Qt::NoScrollPhase, false);
    QApplication::sendEvent(&w, &wheel);
    QVERIFY(std::abs(w.camera().distance - c0.distance / 1.21) < 1e-6 * c0.distance);

    // Right-button drag zooms too.
    const double d3 = w.camera().distance;
    QTest::mousePress(&w, Qt::RightButton, {}, QPoint(200, 150));
    QTest::mouseMove(&w, QPoint(200, 200));
    QTest::mouseRelease(&w, Qt::RightButton, {}, QPoint(200, 200));
    QVERIFY(w.camera().distance > d3 * 1.2);

    QVERIFY(!w.grabFrame().isNull());
    QCOMPARE(w.glErrorCount(), 0);
    QCOMPARE(VtkWidget::vtkMessageCount(), 0);
}

void TstView3dWidget::orbitKeepsZUpAndAvoidsThePole() {
    VtkWidget w;
    WorkspaceScene scene(w.renderer(), delta::RobotProfile::thesisPrototype());
    scene.setView(WorkspaceScene::View::Iso);
    for (int i = 0; i < 20; ++i)
        w.orbit(10, 10); // 200° of elevation asked for: stops short of the pole
    const VtkWidget::Camera c = w.camera();
    const double dz = (c.position[2] - c.focalPoint[2]) / c.distance;
    QVERIFY(dz > 0.999 && dz < 1.0);
    QVERIFY(std::isfinite(c.viewUp[0]) && std::isfinite(c.viewUp[1]));
    w.orbit(0, -120);
    QVERIFY(w.camera().viewUp[2] > 0.4); // screen up is world up again once off the pole
}

void TstView3dWidget::decimatedPathWhileTheMouseMovesTheCamera() {
    using Drawn = WorkspaceScene::PathDrawn;
    VtkWidget w;
    WorkspaceScene scene(w.renderer(), delta::RobotProfile::thesisPrototype());
    // Four long rows of small drawing moves: they decimate to a few segments each.
    delta::Program job;
    job.startMm = {-100, -60, 100};
    for (int r = 0; r < 4; ++r)
        for (int i = 0; i <= 400; ++i)
            job.steps.push_back(
                delta::Step::move({-100 + 0.5 * i, -60 + 20.0 * r + ((i & 1) ? 0.03 : 0.0), 100}, 20, i == 0));
    scene.setProgram(job);
    w.resize(400, 300);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    w.grabFrame();
    QVERIFY(!w.interacting());
    QCOMPARE(scene.lastPathDrawn(), Drawn::Full);

    // A left-button drag: interacting from the press; the frames it causes draw the decimated
    // path; the release ends it and the frame that follows draws the full path.
    QTest::mousePress(&w, Qt::LeftButton, {}, QPoint(100, 150));
    QVERIFY(w.interacting());
    QCOMPARE(w.desiredUpdateRate(), VtkWidget::kInteractiveUpdateRate);
    int frames = w.frameCount();
    QTest::mouseMove(&w, QPoint(140, 150));
    QTRY_VERIFY(w.frameCount() > frames); // orbit() asked for a repaint
    QCOMPARE(scene.lastPathDrawn(), Drawn::Decimated);
    frames = w.frameCount();
    QTest::mouseRelease(&w, Qt::LeftButton, {}, QPoint(140, 150));
    QVERIFY(!w.interacting());
    QCOMPARE(w.desiredUpdateRate(), VtkWidget::kStillUpdateRate);
    QTRY_VERIFY(w.frameCount() > frames); // the still frame
    QCOMPARE(scene.lastPathDrawn(), Drawn::Full);

    // The wheel: interacting until kWheelSettleMs after the last notch, then a still frame. Every
    // frame records whether it was interacting and which path it drew.
    std::vector<std::pair<bool, Drawn>> seen;
    QObject::connect(&w, &VtkWidget::frameRendered, &w,
                     [&] { seen.emplace_back(w.interacting(), scene.lastPathDrawn()); });
    QWheelEvent wheel(QPointF(200, 150), w.mapToGlobal(QPointF(200, 150)), QPoint(), QPoint(0, 120), Qt::NoButton,
                      Qt::NoModifier, Qt::NoScrollPhase, false);
    QApplication::sendEvent(&w, &wheel);
    QVERIFY(w.interacting());
    w.renderNow();
    QTRY_VERIFY_WITH_TIMEOUT(!w.interacting(), 5000);
    QTRY_VERIFY(!seen.empty() && !seen.back().first); // the still frame after the wheel settled
    QVERIFY(seen.size() >= 2);
    for (const auto& [moving, drawn] : seen)
        QCOMPARE(drawn, moving ? Drawn::Decimated : Drawn::Full);
    QCOMPARE(w.glErrorCount(), 0);
    QCOMPARE(VtkWidget::vtkMessageCount(), 0);
}

QTEST_MAIN(TstView3dWidget)
#include "tst_view3d_widget_gl.moc"
