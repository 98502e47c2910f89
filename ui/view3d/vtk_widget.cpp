// VtkWidget: VTK render window in a native X11 child window of a Qt 6 widget, with orbit / pan / zoom.
#include "ui/view3d/vtk_widget.h"

#include <QElapsedTimer>
#include <QGuiApplication>
#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>

#include <vtkCamera.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkOutputWindow.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>
#include <vtk_glew.h>

#if defined(__SANITIZE_ADDRESS__)
#include <dlfcn.h>
#include <link.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <numbers>

namespace delta::ui {

namespace {

// Counts (and keeps the last of) VTK's error and warning messages, still printing them to stderr.
class CountingOutputWindow : public vtkOutputWindow {
public:
    static CountingOutputWindow* New();
    vtkTypeMacro(CountingOutputWindow, vtkOutputWindow)

        void DisplayErrorText(const char* text) override {
        note(text);
    }
    void DisplayWarningText(const char* text) override { note(text); }
    void DisplayGenericWarningText(const char* text) override { note(text); }

    int count = 0;
    QString last;

private:
    void note(const char* text) {
        ++count;
        last = QString::fromUtf8(text);
        vtkOutputWindow::DisplayText(text);
    }
};
vtkStandardNewMacro(CountingOutputWindow);

CountingOutputWindow* messageSink() {
    static vtkSmartPointer<CountingOutputWindow> sink;
    static std::once_flag once;
    std::call_once(once, [] {
        sink = vtkSmartPointer<CountingOutputWindow>::New();
        vtkOutputWindow::SetInstance(sink);
    });
    return sink;
}

// Sanitizer builds only: Mesa's driver module (swrast_dri.so under llvmpipe) keeps a few blocks
// referenced from its own globals until the X display closes at exit, then dlclose()s itself, so
// LeakSanitizer finds them unreferenced and reports a leak in "<unknown module>". Pinning the
// loaded driver modules (RTLD_NODELETE) keeps those globals mapped, and the report honest.
void pinGlDriverModules() {
#if defined(__SANITIZE_ADDRESS__)
    dl_iterate_phdr(
        [](dl_phdr_info* info, std::size_t, void*) {
            const char* name = info->dlpi_name;
            if (name && std::strstr(name, "_dri.so"))
                static_cast<void>(dlopen(name, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE));
            return 0;
        },
        nullptr);
#endif
}

} // namespace

struct VtkWidget::Vtk {
    vtkNew<vtkRenderWindow> window;
    vtkNew<vtkRenderer> renderer;
};

VtkWidget::VtkWidget(QWidget* parent) : QWidget(parent), m_vtk(new Vtk) {
    messageSink();
    m_native = QGuiApplication::platformName() == QLatin1String("xcb");
    m_vtk->window->AddRenderer(m_vtk->renderer);
    m_vtk->window->SetMultiSamples(0); // VTK's default is 8 (see setMultiSamples)
    m_vtk->window->SetDesiredUpdateRate(kStillUpdateRate);
    m_vtk->renderer->SetBackground(1.0, 1.0, 1.0);
    if (m_native) {
        setAttribute(Qt::WA_NativeWindow);
        setAttribute(Qt::WA_PaintOnScreen);
        setAttribute(Qt::WA_NoSystemBackground);
        setAttribute(Qt::WA_OpaquePaintEvent);
    }
    setFocusPolicy(Qt::StrongFocus);
    setMouseTracking(false);
    setMinimumSize(120, 80);
    m_wheelSettle.setSingleShot(true);
    m_wheelSettle.setInterval(kWheelSettleMs);
    connect(&m_wheelSettle, &QTimer::timeout, this, [this] {
        if (m_drag == Drag::None)
            setInteracting(false);
    });
}

VtkWidget::~VtkWidget() {
    if (m_attached) {
        // Release GL resources while the X window still exists.
        m_vtk->window->Finalize();
    }
    delete m_vtk;
}

vtkRenderWindow* VtkWidget::renderWindow() const {
    return m_vtk->window;
}
void VtkWidget::setMultiSamples(int samples) {
    m_vtk->window->SetMultiSamples(std::max(0, samples));
}
int VtkWidget::multiSamples() const {
    return m_vtk->window->GetMultiSamples();
}
vtkRenderer* VtkWidget::renderer() const {
    return m_vtk->renderer;
}

int VtkWidget::vtkMessageCount() {
    return messageSink()->count;
}
QString VtkWidget::lastVtkMessage() {
    return messageSink()->last;
}

QPaintEngine* VtkWidget::paintEngine() const {
    return m_native ? nullptr : QWidget::paintEngine();
}

QSize VtkWidget::pixelSize() const {
    const qreal dpr = devicePixelRatioF();
    return {std::max(1, int(std::lround(width() * dpr))), std::max(1, int(std::lround(height() * dpr)))};
}

bool VtkWidget::attachWindow() {
    if (m_attached)
        return true;
    if (!m_native || !isVisible())
        return false;
    auto* x11 = qApp->nativeInterface<QNativeInterface::QX11Application>();
    if (!x11 || !x11->display())
        return false;
    m_vtk->window->SetDisplayId(x11->display());
    m_vtk->window->SetWindowId(reinterpret_cast<void*>(winId()));
    const QSize s = pixelSize();
    m_vtk->window->SetSize(s.width(), s.height());
    m_attached = true;
    return true;
}

void VtkWidget::render() {
    if (!attachWindow())
        return;
    const QSize s = pixelSize();
    int* cur = m_vtk->window->GetSize();
    if (cur[0] != s.width() || cur[1] != s.height())
        m_vtk->window->SetSize(s.width(), s.height());
    QElapsedTimer timer;
    timer.start();
    m_vtk->window->Render();
    if (m_frames == 0)
        pinGlDriverModules(); // the driver is loaded by the first frame
    m_vtk->window->MakeCurrent();
    for (GLenum e = glGetError(); e != GL_NO_ERROR; e = glGetError())
        ++m_glErrors;
    m_lastFrameMs = double(timer.nsecsElapsed()) / 1e6;
    ++m_frames;
    emit frameRendered(m_lastFrameMs);
}

void VtkWidget::renderNow() {
    render();
}

QImage VtkWidget::grabFrame() {
    render();
    if (!m_attached)
        return {};
    int* size = m_vtk->window->GetSize();
    const int w = size[0], h = size[1];
    vtkNew<vtkUnsignedCharArray> pixels;
    // front = 0: the render framebuffer that the frame was drawn into (still intact after Frame()).
    if (m_vtk->window->GetRGBACharPixelData(0, 0, w - 1, h - 1, 0, pixels) == 0)
        return {};
    QImage image(w, h, QImage::Format_RGBA8888);
    const unsigned char* src = pixels->GetPointer(0);
    // GL rows run bottom-up, QImage rows top-down.
    for (int y = 0; y < h; ++y)
        std::memcpy(image.scanLine(h - 1 - y), src + std::size_t(y) * std::size_t(w) * 4, std::size_t(w) * 4);
    return image.convertToFormat(QImage::Format_RGB32);
}

void VtkWidget::paintEvent(QPaintEvent* event) {
    if (m_native) {
        render();
        return;
    }
    QWidget::paintEvent(event);
    QPainter p(this);
    p.fillRect(rect(), palette().window());
    p.drawText(
        rect(), Qt::AlignCenter | Qt::TextWordWrap,
        tr("The 3D view needs an X11 display with OpenGL (platform \"%1\").").arg(QGuiApplication::platformName()));
}

void VtkWidget::resizeEvent(QResizeEvent* event) {
    QWidget::resizeEvent(event);
    if (m_attached) {
        const QSize s = pixelSize();
        m_vtk->window->SetSize(s.width(), s.height());
    }
    update();
}

void VtkWidget::setInteracting(bool interacting) {
    if (interacting == m_interacting)
        return;
    m_interacting = interacting;
    m_vtk->window->SetDesiredUpdateRate(interacting ? kInteractiveUpdateRate : kStillUpdateRate);
    if (!interacting) {
        m_wheelSettle.stop();
        update(); // the still, full-quality frame
    }
}

double VtkWidget::desiredUpdateRate() const {
    return m_vtk->window->GetDesiredUpdateRate();
}

VtkWidget::Camera VtkWidget::camera() const {
    vtkCamera* cam = m_vtk->renderer->GetActiveCamera();
    Camera c;
    cam->GetPosition(c.position.data());
    cam->GetFocalPoint(c.focalPoint.data());
    cam->GetViewUp(c.viewUp.data());
    c.distance = cam->GetDistance();
    return c;
}

void VtkWidget::orbit(double azimuthDeg, double elevationDeg) {
    // A turntable about the world's vertical (Z) through the focal point: azimuth turns about Z,
    // elevation tilts towards or away from the pole, kept short of it so "up" stays defined.
    vtkCamera* cam = m_vtk->renderer->GetActiveCamera();
    double fp[3], pos[3];
    cam->GetFocalPoint(fp);
    cam->GetPosition(pos);
    const double ox = pos[0] - fp[0], oy = pos[1] - fp[1], oz = pos[2] - fp[2];
    const double r = std::sqrt(ox * ox + oy * oy + oz * oz);
    if (!(r > 0))
        return;
    constexpr double kDeg = std::numbers::pi / 180.0;
    const double az = std::atan2(oy, ox) + azimuthDeg * kDeg;
    const double el =
        std::clamp(std::asin(std::clamp(oz / r, -1.0, 1.0)) + elevationDeg * kDeg, -89.9 * kDeg, 89.9 * kDeg);
    cam->SetPosition(fp[0] + r * std::cos(el) * std::cos(az), fp[1] + r * std::cos(el) * std::sin(az),
                     fp[2] + r * std::sin(el));
    cam->SetViewUp(0, 0, 1);
    cam->OrthogonalizeViewUp();
    m_vtk->renderer->ResetCameraClippingRange();
    update();
}

void VtkWidget::pan(double dxViewFraction, double dyViewFraction) {
    vtkCamera* cam = m_vtk->renderer->GetActiveCamera();
    double viewHeight = 0;
    if (cam->GetParallelProjection())
        viewHeight = 2 * cam->GetParallelScale();
    else
        viewHeight = 2 * cam->GetDistance() * std::tan(cam->GetViewAngle() * std::numbers::pi / 360.0);
    double up[3], dir[3], right[3];
    cam->GetViewUp(up);
    cam->GetDirectionOfProjection(dir);
    right[0] = dir[1] * up[2] - dir[2] * up[1];
    right[1] = dir[2] * up[0] - dir[0] * up[2];
    right[2] = dir[0] * up[1] - dir[1] * up[0];
    double fp[3], pos[3];
    cam->GetFocalPoint(fp);
    cam->GetPosition(pos);
    for (int i = 0; i < 3; ++i) {
        const double d = (-dxViewFraction * right[i] + dyViewFraction * up[i]) * viewHeight;
        fp[i] += d;
        pos[i] += d;
    }
    cam->SetFocalPoint(fp);
    cam->SetPosition(pos);
    m_vtk->renderer->ResetCameraClippingRange();
    update();
}

void VtkWidget::zoom(double factor) {
    if (!(factor > 0))
        return;
    vtkCamera* cam = m_vtk->renderer->GetActiveCamera();
    if (cam->GetParallelProjection())
        cam->SetParallelScale(cam->GetParallelScale() / factor);
    else
        cam->Dolly(factor);
    m_vtk->renderer->ResetCameraClippingRange();
    update();
}

void VtkWidget::mousePressEvent(QMouseEvent* event) {
    m_lastMouse = event->position().toPoint();
    const bool shift = event->modifiers() & Qt::ShiftModifier;
    if (event->button() == Qt::LeftButton)
        m_drag = shift ? Drag::Pan : Drag::Orbit;
    else if (event->button() == Qt::MiddleButton)
        m_drag = Drag::Pan;
    else if (event->button() == Qt::RightButton)
        m_drag = Drag::Zoom;
    if (m_drag != Drag::None)
        setInteracting(true);
    event->accept();
}

void VtkWidget::mouseMoveEvent(QMouseEvent* event) {
    if (m_drag == Drag::None)
        return;
    const QPoint p = event->position().toPoint();
    const QPoint d = p - m_lastMouse;
    m_lastMouse = p;
    const double h = std::max(1, height());
    switch (m_drag) {
    case Drag::Orbit:
        // A drag across the full height turns the view by 180°.
        orbit(-d.x() * 180.0 / h, d.y() * 180.0 / h);
        break;
    case Drag::Pan:
        pan(d.x() / h, d.y() / h);
        break;
    case Drag::Zoom:
        zoom(std::pow(1.01, -d.y()));
        break;
    case Drag::None:
        break;
    }
    event->accept();
}

void VtkWidget::mouseReleaseEvent(QMouseEvent* event) {
    if (m_drag != Drag::None) {
        m_drag = Drag::None;
        setInteracting(false);
    }
    event->accept();
}

void VtkWidget::wheelEvent(QWheelEvent* event) {
    const double steps = event->angleDelta().y() / 120.0;
    setInteracting(true);
    m_wheelSettle.start(); // still again kWheelSettleMs after the last notch
    zoom(std::pow(1.1, steps));
    event->accept();
}

} // namespace delta::ui
