// TraceActor: the path the robot really drew (a trace's measured positions) in the 3D scene, over the commanded
// toolpath: one polyline per run of samples with a known position, each point coloured by its contour error
// (green at 0, yellow at half the scale, red from the scale on), drawn a little wider than the toolpath.
#pragma once

#include "ui/view3d/scene_actors.h"

#include <Eigen/Core>

#include <cstddef>
#include <optional>
#include <vector>

class vtkActor;
class vtkPolyData;
class vtkRenderer;

namespace delta::ui {

class TraceActor : ScenePart {
public:
    // Adds the (empty) actor to `renderer` (which must outlive it); the destructor removes it.
    explicit TraceActor(vtkRenderer* renderer);
    ~TraceActor();

    // The measured positions in order (nullopt: unknown, which breaks the line) and each one's contour
    // error [mm] (same length; nullopt where the sample was not judged). scaleMm: the error drawn red.
    void setTrace(const std::vector<std::optional<Eigen::Vector3d>>& points,
                  const std::vector<std::optional<double>>& errorMm, double scaleMm);
    void clear();
    void setVisible(bool visible);
    bool visible() const { return visible_; }
    std::size_t pointCount() const;
    std::size_t lineCount() const;
    // The colour of point i as drawn.
    Rgb pointColor(std::size_t i) const;
    // The colour an error is drawn in (grey when not judged).
    static Rgb errorColor(std::optional<double> errorMm, double scaleMm);

private:
    Ptr<vtkPolyData> data_;
    Ptr<vtkActor> actor_;
    bool visible_ = true;
};

} // namespace delta::ui
