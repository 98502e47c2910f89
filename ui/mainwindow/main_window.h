// MainWindow: arranges the panels in docks, owns the menus, tool bar and status bar, and wires
// panels to the session.
#pragma once

#include "core/profile/robot_profile.h"

#include <QMainWindow>
#include <QPointer>

class QAction;
class QLabel;
class QMenu;
class QToolBar;
class QDockWidget;

namespace delta::device {
class RobotSession;
class JobStreamer;
enum class RobotState;
} // namespace delta::device

namespace delta::ui {

class SketchModel;
class SketchPanel;
class GcodePanel;
class ConnectionPanel;
class JogPanel;
class ConsolePanel;

// What the window works on; created and owned by the studio (ui/studio/studio.h).
struct Services {
    device::RobotSession* session = nullptr;
    device::JobStreamer* streamer = nullptr;
    SketchModel* sketch = nullptr;
    RobotProfile profile = RobotProfile::thesisPrototype();
    QString profilePath; // where the profile was loaded from (empty: built in)
};

class MainWindow : public QMainWindow {
    Q_OBJECT
public:
    explicit MainWindow(const Services& services, QWidget* parent = nullptr);
    ~MainWindow() override;

    // Adds a panel as a dock (the 3D view, PID tuning and any later panel plug in here): `id`
    // is the stable object name used for the saved layout, `title` the translated dock title.
    // The dock gets a toggle in the View menu. The window takes ownership of `panel`.
    QDockWidget* addPanel(const QString& id, const QString& title, QWidget* panel,
                          Qt::DockWidgetArea area = Qt::RightDockWidgetArea);
    QDockWidget* dock(const QString& id) const;

    SketchPanel* sketchPanel() const { return sketchPanel_; }
    GcodePanel* gcodePanel() const { return gcodePanel_; }
    ConnectionPanel* connectionPanel() const { return connectionPanel_; }
    JogPanel* jogPanel() const { return jogPanel_; }
    ConsolePanel* consolePanel() const { return consolePanel_; }
    QAction* emergencyStopAction() const { return estop_; }
    const Services& services() const { return services_; }

    // Loads a sketch or G-code file; an error is shown in a message box and in the status bar.
    bool openSketchFile(const QString& path, bool quiet = false);
    bool saveSketchFile(const QString& path);
    bool openGcodeFile(const QString& path, bool quiet = false);
    // Restores geometry and dock layout from QSettings (call after all panels are added).
    void restoreLayout();
    // The preferred size (1400×900), bounded by the available area of the window's screen.
    void fitToScreen();

protected:
    void showEvent(QShowEvent* event) override;
    void closeEvent(QCloseEvent* event) override;

private:
    QWidget* scrollable(QWidget* panel);
    void createPanels();
    void createActions();
    void createMenus();
    void createStatusBar();
    void wireSession();
    void updateStatus();
    void updateTitle();
    void showShortcuts();
    void about();
    static QString stateText(device::RobotState state);
    void newSketch();
    void openSketch();
    void saveSketch();
    void saveSketchAs();
    void importSvg();
    void openGcode();
    void saveGcode();

    Services services_;
    SketchPanel* sketchPanel_ = nullptr;
    GcodePanel* gcodePanel_ = nullptr;
    ConnectionPanel* connectionPanel_ = nullptr;
    JogPanel* jogPanel_ = nullptr;
    ConsolePanel* consolePanel_ = nullptr;
    QMenu* viewMenu_ = nullptr;
    QMenu* panelsMenu_ = nullptr;
    QToolBar* mainToolBar_ = nullptr;
    QAction* estop_ = nullptr;
    // The File menu's actions.
    struct FileActions {
        QAction* newSketch = nullptr;
        QAction* openSketch = nullptr;
        QAction* saveSketch = nullptr;
        QAction* saveSketchAs = nullptr;
        QAction* importSvg = nullptr;
        QAction* openGcode = nullptr;
        QAction* saveGcode = nullptr;
        QAction* quit = nullptr;
    };
    // The Edit menu's actions (on the sketch).
    struct EditActions {
        QAction* undo = nullptr;
        QAction* redo = nullptr;
        QAction* remove = nullptr;
        QAction* clearSketch = nullptr;
    };
    // The status bar's permanent fields.
    struct StatusLabels {
        QLabel* connection = nullptr;
        QLabel* state = nullptr;
        QLabel* position = nullptr;
        QLabel* alarm = nullptr;
        QLabel* cursor = nullptr;
    };
    FileActions file_;
    EditActions edit_;
    QAction* fit_ = nullptr;
    QAction* resetLayout_ = nullptr;
    QAction* shortcuts_ = nullptr;
    QAction* about_ = nullptr;
    StatusLabels statusLabels_;
    QString sketchPath_;
    QString alarm_; // the last alarm's text, shown while the session is in Alarm
    QByteArray defaultState_;
    bool fitOnShow_ = true; // no saved geometry: fit the screen once the frame is known
};

} // namespace delta::ui
