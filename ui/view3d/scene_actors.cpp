// Small VTK helpers shared by the 3D scene's parts.
#include "ui/view3d/scene_actors.h"

#include <vtkActor.h>
#include <vtkAlgorithm.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>

namespace delta::ui {

void setColor(vtkActor* actor, const Rgb& c, double ambient, double diffuse) {
    actor->GetProperty()->SetColor(c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
    actor->GetProperty()->SetAmbient(ambient);
    actor->GetProperty()->SetDiffuse(diffuse);
    actor->GetProperty()->SetSpecular(0.0);
}

Ptr<vtkActor> makeActor(vtkAlgorithm* source) {
    auto mapper = Ptr<vtkPolyDataMapper>::New();
    mapper->SetInputConnection(source->GetOutputPort());
    auto actor = Ptr<vtkActor>::New();
    actor->SetMapper(mapper);
    return actor;
}

Ptr<vtkActor> makeActor(vtkPolyData* data) {
    auto mapper = Ptr<vtkPolyDataMapper>::New();
    mapper->SetInputData(data);
    auto actor = Ptr<vtkActor>::New();
    actor->SetMapper(mapper);
    return actor;
}

Ptr<vtkActor> makeRgbActor(vtkPolyData* data, ScalarsOn on) {
    Ptr<vtkActor> actor = makeActor(data);
    auto* mapper = vtkPolyDataMapper::SafeDownCast(actor->GetMapper());
    if (on == ScalarsOn::Cells)
        mapper->SetScalarModeToUseCellData();
    else
        mapper->SetScalarModeToUsePointData();
    mapper->SetColorModeToDirectScalars();
    return actor;
}

Ptr<vtkActor> makeLineActor(vtkPolyData* data, const Rgb& c, double widthPx) {
    Ptr<vtkActor> actor = makeActor(data);
    setColor(actor, c, 1.0, 0.0);
    actor->GetProperty()->SetLineWidth(float(widthPx));
    actor->GetProperty()->LightingOff();
    return actor;
}

} // namespace delta::ui
