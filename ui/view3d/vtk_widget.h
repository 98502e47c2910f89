// VtkWidget: a Qt 6 widget that hosts a VTK render window as a native X11 child window (the Qt 6 ↔ VTK bridge).
//
// Debian's VTK Qt module is built for Qt 5, so this is the project's own bridge (see
// docs/architecture.md, "3D view"): the widget is a native window that Qt never paints
// (WA_NativeWindow + WA_PaintOnScreen, paintEngine() == nullptr); VTK's own vtkRenderWindow is
// given the X display and the widget's window id and renders into it in paintEvent(). Mouse and
// wheel events drive the camera with the widget's own orbit / pan / zoom code.
//
// Interaction: while the camera is being moved (a mouse drag, wheel zooms until 250 ms after the
// last notch, or setInteracting(true)) the render window's desired update rate is 30 frames/s,
// otherwise 0.0001 (still), VTK's convention for level-of-detail props; WorkspaceScene draws a
// decimated toolpath while it is high. Ending an interaction schedules a full-quality frame.
//
// On a platform other than xcb (Qt's offscreen platform in the widget tests, Wayland without
// XWayland) the widget renders nothing and paints a short notice instead; isRendering() says which.
#pragma once

#include <QImage>
#include <QPoint>
#include <QTimer>
#include <QWidget>

#include <array>

class vtkRenderWindow;
class vtkRenderer;

namespace delta::ui {

class VtkWidget : public QWidget {
    Q_OBJECT
public:
    explicit VtkWidget(QWidget* parent = nullptr);
    ~VtkWidget() override;

    // True when the widget renders through VTK (xcb platform); false: it shows a notice only.
    bool isRendering() const { return m_native; }

    vtkRenderWindow* renderWindow() const;
    // Multisample anti-aliasing: samples per pixel, 0 (the default) for none. A software
    // rasteriser (Mesa llvmpipe) shades every sample, so 8× costs several times the frame time.
    // Takes effect only before the first frame.
    void setMultiSamples(int samples);
    int multiSamples() const;
    vtkRenderer* renderer() const;

    // Renders now (if the window is mapped) and returns the frame read back from the GL back
    // buffer, at the render window's size; a null image when not rendering.
    QImage grabFrame();

    // Renders now, synchronously (no-op when the window is not visible or not rendering).
    void renderNow();

    // OpenGL errors (glGetError after each frame) and VTK error/warning messages seen since the
    // widget was made. Tests require zero.
    int glErrorCount() const { return m_glErrors; }
    static int vtkMessageCount();
    static QString lastVtkMessage();

    // The camera, as plain values (for tests and for saving a view).
    struct Camera {
        std::array<double, 3> position{}, focalPoint{}, viewUp{};
        double distance = 0;
    };
    Camera camera() const;

    // Frames rendered so far and the duration of the last one [ms].
    int frameCount() const { return m_frames; }
    double lastFrameMs() const { return m_lastFrameMs; }

    // The camera is being moved: renders at VTK's interactive update rate (see the top of this
    // file). Mouse drags and wheel zooms set it themselves; false schedules a still frame.
    void setInteracting(bool interacting);
    bool interacting() const { return m_interacting; }
    double desiredUpdateRate() const; // the render window's
    static constexpr double kInteractiveUpdateRate = 30.0;
    static constexpr double kStillUpdateRate = 0.0001;
    static constexpr int kWheelSettleMs = 250;

    // Camera moves, also used by the mouse handlers: orbit by angles [deg] around the focal point,
    // pan by a fraction of the view height, zoom by a factor (> 1 moves closer).
    void orbit(double azimuthDeg, double elevationDeg);
    void pan(double dxViewFraction, double dyViewFraction);
    void zoom(double factor);

    QPaintEngine* paintEngine() const override;

signals:
    // After each frame, with its duration [ms].
    void frameRendered(double ms);

protected:
    void paintEvent(QPaintEvent* event) override;
    void resizeEvent(QResizeEvent* event) override;
    void mousePressEvent(QMouseEvent* event) override;
    void mouseMoveEvent(QMouseEvent* event) override;
    void mouseReleaseEvent(QMouseEvent* event) override;
    void wheelEvent(QWheelEvent* event) override;

private:
    bool attachWindow();
    void render();
    QSize pixelSize() const;

    struct Vtk;
    Vtk* m_vtk = nullptr;
    bool m_native = false;
    bool m_attached = false;
    bool m_interacting = false;
    QTimer m_wheelSettle;
    int m_glErrors = 0;
    int m_frames = 0;
    double m_lastFrameMs = 0;
    enum class Drag { None, Orbit, Pan, Zoom } m_drag = Drag::None;
    QPoint m_lastMouse;
};

} // namespace delta::ui
