// View3dPanel: the 3D workspace dock — the VTK view with camera presets and layer toggles, fed with the robot state and
// the loaded job.
//
// MainWindow connects the session's position telemetry to setCounts() and the job's progress to
// setProgress(); the panel coalesces redraws to at most one per 33 ms.
#pragma once

#include "core/kinematics/kinematics.h"
#include "core/profile/robot_profile.h"

#include <QElapsedTimer>
#include <QTimer>
#include <QWidget>

#include <array>
#include <memory>

class QAction;
class QCheckBox;
class QLabel;

namespace delta {
struct Program;
}

namespace delta::ui {

class VtkWidget;
class WorkspaceScene;
class TraceActor;

class View3dPanel : public QWidget {
    Q_OBJECT
public:
    explicit View3dPanel(const RobotProfile& profile, QWidget* parent = nullptr);
    ~View3dPanel() override;

    VtkWidget* view() const { return view_; }
    WorkspaceScene& scene() { return *scene_; }

    void setProfile(const RobotProfile& profile);
    void setProgram(const Program& program);
    void clearProgram();
    // The measured path over the toolpath (ui/view3d/trace_actor.h), and its checkbox shown.
    TraceActor& trace() { return *trace_; }
    void traceChanged();

public slots:
    void setProgress(qint64 stepsDone);
    void setCounts(const std::array<qint32, 3>& counts);
    // False while the robot's position is unknown (not homed): the model keeps its pose and the
    // readout says so instead of showing that pose as the robot's.
    void setPoseKnown(bool known);
    void setDrops(double a, double b, double c);
    void setEffectorPosition(double xMm, double yMm, double zMm);
    void setWorkspaceVisible(bool visible);
    void setXyRegionVisible(bool visible);
    void setToolpathVisible(bool visible);
    void viewIso();
    void viewTop();
    void viewFront();
    void resetCamera();

private:
    void scheduleRender();
    void updateInfo();

    VtkWidget* view_ = nullptr;
    std::unique_ptr<WorkspaceScene> scene_;
    std::unique_ptr<TraceActor> trace_;
    QCheckBox* traced_ = nullptr;
    QAction* tracedAction_ = nullptr;
    QCheckBox* workspace_ = nullptr;
    QCheckBox* xy_ = nullptr;
    QCheckBox* path_ = nullptr;
    QLabel* info_ = nullptr;
    bool poseKnown_ = false;
    QTimer renderTimer_;
};

} // namespace delta::ui
