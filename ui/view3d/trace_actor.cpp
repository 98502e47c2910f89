// The measured path in the 3D scene, coloured by its contour error (trace_actor.h).
#include "ui/view3d/trace_actor.h"

#include <vtkActor.h>
#include <vtkCellArray.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <cmath>

namespace delta::ui {

TraceActor::TraceActor(vtkRenderer* renderer) : ScenePart(renderer) {
    data_ = Ptr<vtkPolyData>::New();
    clear();
    actor_ = makeRgbActor(data_, ScalarsOn::Points);
    actor_->GetProperty()->SetLineWidth(3.0f);
    actor_->GetProperty()->LightingOff();
    actor_->PickableOff();
    renderer_->AddActor(actor_);
}

TraceActor::~TraceActor() {
    renderer_->RemoveActor(actor_);
}

Rgb TraceActor::errorColor(std::optional<double> errorMm, double scaleMm) {
    if (!errorMm || !std::isfinite(*errorMm) || !(scaleMm > 0))
        return {150, 150, 150};
    const double f = std::clamp(*errorMm / scaleMm, 0.0, 1.0);
    // green (30, 160, 60) → yellow (230, 190, 20) → red (210, 30, 30)
    const auto mix = [](double a, double b, double t) { return std::uint8_t(std::lround(a + (b - a) * t)); };
    if (f < 0.5) {
        const double t = f / 0.5;
        return {mix(30, 230, t), mix(160, 190, t), mix(60, 20, t)};
    }
    const double t = (f - 0.5) / 0.5;
    return {mix(230, 210, t), mix(190, 30, t), mix(20, 30, t)};
}

void TraceActor::setTrace(const std::vector<std::optional<Eigen::Vector3d>>& points,
                          const std::vector<std::optional<double>>& errorMm, double scaleMm) {
    auto pts = Ptr<vtkPoints>::New();
    auto lines = Ptr<vtkCellArray>::New();
    auto colors = Ptr<vtkUnsignedCharArray>::New();
    colors->SetNumberOfComponents(3);
    colors->SetName("error");
    std::vector<vtkIdType> run;
    const auto endRun = [&] {
        if (run.size() >= 2)
            lines->InsertNextCell(vtkIdType(run.size()), run.data());
        run.clear();
    };
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (!points[i]) {
            endRun();
            continue;
        }
        const vtkIdType id = pts->InsertNextPoint(points[i]->x(), points[i]->y(), points[i]->z());
        const Rgb c = errorColor(i < errorMm.size() ? errorMm[i] : std::nullopt, scaleMm);
        colors->InsertNextTypedTuple(c.data());
        run.push_back(id);
    }
    endRun();
    data_->SetPoints(pts);
    data_->SetLines(lines);
    data_->GetPointData()->SetScalars(colors);
    data_->Modified();
    actor_->SetVisibility(visible_ && pts->GetNumberOfPoints() > 0);
}

void TraceActor::clear() {
    data_->SetPoints(Ptr<vtkPoints>::New());
    data_->SetLines(Ptr<vtkCellArray>::New());
    data_->GetPointData()->SetScalars(nullptr);
    data_->Modified();
    if (actor_)
        actor_->SetVisibility(false);
}

void TraceActor::setVisible(bool visible) {
    visible_ = visible;
    actor_->SetVisibility(visible_ && pointCount() > 0);
}

std::size_t TraceActor::pointCount() const {
    return std::size_t(data_->GetNumberOfPoints());
}

std::size_t TraceActor::lineCount() const {
    return std::size_t(data_->GetNumberOfLines());
}

Rgb TraceActor::pointColor(std::size_t i) const {
    auto* colors = vtkUnsignedCharArray::SafeDownCast(data_->GetPointData()->GetScalars());
    Rgb c{0, 0, 0};
    if (colors && vtkIdType(i) < colors->GetNumberOfTuples())
        colors->GetTypedTuple(vtkIdType(i), c.data());
    return c;
}

} // namespace delta::ui
