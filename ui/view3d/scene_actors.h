// Small VTK helpers shared by the 3D scene's parts (robot, workspace layers, toolpath): making an
// actor on a source or a polydata, giving it a flat colour, and the parts' common base.
#pragma once

#include "ui/view3d/workspace_scene.h"

#include <vtkSmartPointer.h>

class vtkActor;
class vtkAlgorithm;
class vtkPolyData;
class vtkRenderer;

namespace delta::ui {

template <typename T> using Ptr = vtkSmartPointer<T>;

void setColor(vtkActor* actor, const Rgb& c, double ambient = 0.3, double diffuse = 0.7);
Ptr<vtkActor> makeActor(vtkAlgorithm* source);
Ptr<vtkActor> makeActor(vtkPolyData* data);
// An actor drawn in its data's RGB scalars (per cell or per point), used as they are.
enum class ScalarsOn { Cells, Points };
Ptr<vtkActor> makeRgbActor(vtkPolyData* data, ScalarsOn on);
// An unlit line actor of one colour, `widthPx` wide.
Ptr<vtkActor> makeLineActor(vtkPolyData* data, const Rgb& c, double widthPx);

// A part of the scene on one renderer (which must outlive it); not copyable: its actors are its own.
class ScenePart {
protected:
    explicit ScenePart(vtkRenderer* renderer) : renderer_(renderer) {}
    ~ScenePart() = default;
    ScenePart(const ScenePart&) = delete;
    ScenePart& operator=(const ScenePart&) = delete;
    vtkRenderer* renderer_;
};

} // namespace delta::ui
