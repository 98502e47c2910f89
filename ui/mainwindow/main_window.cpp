// MainWindow: builds the window, owns the actions and wires signals in one place; panels do the
// work.
#include "ui/mainwindow/main_window.h"

#include "device/robot_session.h"
#include "ui/common/save_file_dialog.h"
#include "ui/connection/connection_panel.h"
#include "ui/console/console_panel.h"
#include "ui/gcode/gcode_panel.h"
#include "ui/jog/jog_panel.h"
#include "ui/sketch/sketch_document.h"
#include "ui/sketch/sketch_panel.h"

#include <QAction>
#include <QApplication>
#include <QCloseEvent>
#include <QDockWidget>
#include <QFileDialog>
#include <QFileInfo>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QScreen>
#include <QScrollArea>
#include <QScrollBar>
#include <QSettings>
#include <QStatusBar>
#include <QStyle>
#include <QTextBrowser>
#include <QToolBar>
#include <QToolButton>
#include <QUndoStack>
#include <QWindow>

namespace delta::ui {

namespace {
constexpr int kLayoutVersion = 2; // 2: the 3D view, PID and calibration docks
QString settingsKey(const char* key) {
    return QString::fromLatin1(key);
}
} // namespace

MainWindow::MainWindow(const Services& services, QWidget* parent) : QMainWindow(parent), services_(services) {
    setObjectName(QStringLiteral("mainWindow"));
    setWindowIcon(QIcon(QStringLiteral(":/deltastudio/icons/deltastudio.svg")));
    setDockOptions(QMainWindow::AnimatedDocks | QMainWindow::AllowTabbedDocks | QMainWindow::AllowNestedDocks);
    createPanels();
    createActions();
    createMenus();
    createStatusBar();
    wireSession();
    updateStatus();
    updateTitle();
    fitToScreen();
}

void MainWindow::fitToScreen() {
    // 1400×900 where the screen has room, else the screen's available area (a laptop's 1366×768
    // or 1280×720): the panels scroll or fold, nothing demands more (see tests/ui/tst_window_layout).
    const QSize preferred(1400, 900);
    const QScreen* s = screen();
    if (!s) {
        resize(preferred);
        return;
    }
    const QRect avail = s->availableGeometry();
    // The frame (title bar, borders) counts too once the platform knows it.
    const QMargins frame = windowHandle() ? windowHandle()->frameMargins() : QMargins();
    const QSize room = avail.size() - QSize(frame.left() + frame.right(), frame.top() + frame.bottom());
    resize(preferred.boundedTo(room));
    if (!avail.contains(geometry()))
        move(avail.topLeft());
}

QWidget* MainWindow::scrollable(QWidget* panel) {
    // A panel taller than its dock scrolls instead of pushing the window's minimum size up.
    auto* scroll = new QScrollArea(this);
    scroll->setObjectName(panel->objectName() + QStringLiteral("Scroll"));
    scroll->setFrameShape(QFrame::NoFrame);
    scroll->setWidgetResizable(true);
    scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAsNeeded);
    scroll->setWidget(panel);
    // As wide as the panel needs: only the height scrolls.
    scroll->setMinimumWidth(panel->minimumSizeHint().width() + scroll->verticalScrollBar()->sizeHint().width());
    return scroll;
}

MainWindow::~MainWindow() = default;

QDockWidget* MainWindow::addPanel(const QString& id, const QString& title, QWidget* panel, Qt::DockWidgetArea area) {
    auto* dockWidget = new QDockWidget(title, this);
    dockWidget->setObjectName(id);
    dockWidget->setWidget(panel);
    dockWidget->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable |
                            QDockWidget::DockWidgetClosable);
    addDockWidget(area, dockWidget);
    if (panelsMenu_)
        panelsMenu_->addAction(dockWidget->toggleViewAction());
    return dockWidget;
}

QDockWidget* MainWindow::dock(const QString& id) const {
    return findChild<QDockWidget*>(id, Qt::FindDirectChildrenOnly);
}

void MainWindow::createPanels() {
    sketchPanel_ = new SketchPanel(services_.sketch, this);
    setCentralWidget(sketchPanel_);
    connectionPanel_ = new ConnectionPanel(services_.session, this);
    jogPanel_ = new JogPanel(services_.session, services_.profile, this);
    gcodePanel_ = new GcodePanel(services_.session, services_.streamer, services_.sketch, services_.profile, this);
    consolePanel_ = new ConsolePanel(services_.session, this);
    viewMenu_ = nullptr;
    QDockWidget* conn = addPanel(QStringLiteral("connectionDock"), tr("Connection"), scrollable(connectionPanel_),
                                 Qt::LeftDockWidgetArea);
    QDockWidget* jog =
        addPanel(QStringLiteral("jogDock"), tr("Jog and home"), scrollable(jogPanel_), Qt::LeftDockWidgetArea);
    splitDockWidget(conn, jog, Qt::Vertical);
    addPanel(QStringLiteral("gcodeDock"), tr("G-code and job"), gcodePanel_, Qt::RightDockWidgetArea);
    addPanel(QStringLiteral("consoleDock"), tr("Console"), consolePanel_, Qt::BottomDockWidgetArea);
    sketchPanel_->setWorkspaceProvider(
        [profile = services_.profile](double z) { return workspaceRegionAt(profile, z); },
        [profile = services_.profile](QPointF p, double z) { return pointReachable(profile, p, z); });
}

void MainWindow::createActions() {
    auto make = [this](const QString& text, const QKeySequence& key, auto slot, const QString& name) {
        auto* a = new QAction(text, this);
        a->setObjectName(name);
        if (!key.isEmpty())
            a->setShortcut(key);
        connect(a, &QAction::triggered, this, slot);
        return a;
    };
    file_.newSketch =
        make(tr("&New sketch"), QKeySequence::New, &MainWindow::newSketch, QStringLiteral("actionNewSketch"));
    file_.openSketch =
        make(tr("&Open sketch…"), QKeySequence::Open, &MainWindow::openSketch, QStringLiteral("actionOpenSketch"));
    file_.saveSketch =
        make(tr("&Save sketch"), QKeySequence::Save, &MainWindow::saveSketch, QStringLiteral("actionSaveSketch"));
    file_.saveSketchAs = make(tr("Save sketch &as…"), QKeySequence(tr("Ctrl+Shift+S")), &MainWindow::saveSketchAs,
                              QStringLiteral("actionSaveSketchAs"));
    file_.importSvg =
        make(tr("&Import SVG…"), QKeySequence(tr("Ctrl+I")), &MainWindow::importSvg, QStringLiteral("actionImportSvg"));
    file_.openGcode = make(tr("Open &G-code…"), QKeySequence(tr("Ctrl+Shift+O")), &MainWindow::openGcode,
                           QStringLiteral("actionOpenGcode"));
    file_.saveGcode = make(tr("Save G-code…"), QKeySequence(tr("Ctrl+Shift+G")), &MainWindow::saveGcode,
                           QStringLiteral("actionSaveGcode"));
    file_.quit = make(tr("&Quit"), QKeySequence::Quit, &QWidget::close, QStringLiteral("actionQuit"));

    QUndoStack* stack = services_.sketch->undoStack();
    edit_.undo = stack->createUndoAction(this, tr("&Undo"));
    edit_.undo->setShortcut(QKeySequence::Undo);
    edit_.undo->setObjectName(QStringLiteral("actionUndo"));
    edit_.redo = stack->createRedoAction(this, tr("&Redo"));
    edit_.redo->setShortcuts({QKeySequence(tr("Ctrl+Shift+Z")), QKeySequence(tr("Ctrl+Y"))});
    edit_.redo->setObjectName(QStringLiteral("actionRedo"));
    edit_.remove = new QAction(tr("&Delete selection"), this);
    edit_.remove->setObjectName(QStringLiteral("actionDelete"));
    edit_.remove->setShortcut(QKeySequence::Delete);
    // Only while the canvas has focus: Delete in an editor deletes text.
    edit_.remove->setShortcutContext(Qt::WidgetShortcut);
    sketchPanel_->canvas()->addAction(edit_.remove);
    connect(edit_.remove, &QAction::triggered, sketchPanel_->canvas(), &SketchCanvas::deleteSelection);
    edit_.clearSketch = new QAction(tr("C&lear sketch"), this);
    connect(edit_.clearSketch, &QAction::triggered, services_.sketch, &SketchModel::clear);
    fit_ = new QAction(tr("&Fit workspace"), this);
    fit_->setShortcut(QKeySequence(tr("Ctrl+0")));
    connect(fit_, &QAction::triggered, sketchPanel_->canvas(), &SketchCanvas::fitWorkspace);
    resetLayout_ = new QAction(tr("&Reset layout"), this);
    connect(resetLayout_, &QAction::triggered, this, [this] { restoreState(defaultState_, kLayoutVersion); });
    shortcuts_ = make(tr("&Keyboard shortcuts"), QKeySequence(tr("F1")), &MainWindow::showShortcuts,
                      QStringLiteral("actionShortcuts"));
    about_ = make(tr("&About DeltaStudio"), QKeySequence(), &MainWindow::about, QStringLiteral("actionAbout"));

    // The emergency stop: always in the tool bar, and Esc / F12 from anywhere in the application.
    estop_ = new QAction(tr("EMERGENCY STOP"), this);
    estop_->setObjectName(QStringLiteral("actionEmergencyStop"));
    estop_->setShortcuts({QKeySequence(Qt::Key_Escape), QKeySequence(Qt::Key_F12)});
    estop_->setShortcutContext(Qt::ApplicationShortcut);
    estop_->setToolTip(tr("Emergency stop: motors off at once, job aborted (Esc or F12)"));
    connect(estop_, &QAction::triggered, this, [this] {
        services_.session->emergencyStop();
        statusBar()->showMessage(tr("Emergency stop sent. Clear the alarm (Robot ▸ Clear alarm) and home again."),
                                 10000);
    });
    addAction(estop_);
}

void MainWindow::createMenus() {
    QMenu* file = menuBar()->addMenu(tr("&File"));
    file->addAction(file_.newSketch);
    file->addAction(file_.openSketch);
    file->addAction(file_.saveSketch);
    file->addAction(file_.saveSketchAs);
    file->addAction(file_.importSvg);
    file->addSeparator();
    file->addAction(file_.openGcode);
    file->addAction(file_.saveGcode);
    file->addSeparator();
    file->addAction(file_.quit);

    QMenu* edit = menuBar()->addMenu(tr("&Edit"));
    edit->addAction(edit_.undo);
    edit->addAction(edit_.redo);
    edit->addSeparator();
    edit->addAction(edit_.remove);
    edit->addAction(edit_.clearSketch);
    QMenu* tools = edit->addMenu(tr("Sketch &tool"));
    for (auto t : {SketchCanvas::Tool::Select, SketchCanvas::Tool::Polyline, SketchCanvas::Tool::Freehand,
                   SketchCanvas::Tool::Line, SketchCanvas::Tool::Rectangle, SketchCanvas::Tool::Circle,
                   SketchCanvas::Tool::Pick, SketchCanvas::Tool::Place})
        tools->addAction(sketchPanel_->toolAction(t));

    QMenu* robot = menuBar()->addMenu(tr("&Robot"));
    robot->addActions(connectionPanel_->menuActions());
    robot->addSeparator();
    robot->addActions(jogPanel_->menuActions());
    robot->addSeparator();
    robot->addAction(estop_);

    QMenu* job = menuBar()->addMenu(tr("&Job"));
    job->addActions(gcodePanel_->menuActions());

    viewMenu_ = menuBar()->addMenu(tr("&View"));
    viewMenu_->addAction(fit_);
    viewMenu_->addSeparator();
    panelsMenu_ = viewMenu_->addMenu(tr("&Panels"));
    for (QDockWidget* d : findChildren<QDockWidget*>(QString(), Qt::FindDirectChildrenOnly))
        panelsMenu_->addAction(d->toggleViewAction());
    viewMenu_->addAction(resetLayout_);

    QMenu* help = menuBar()->addMenu(tr("&Help"));
    help->addAction(shortcuts_);
    help->addAction(about_);

    mainToolBar_ = addToolBar(tr("Main"));
    mainToolBar_->setObjectName(QStringLiteral("mainToolBar"));
    mainToolBar_->setMovable(false);
    mainToolBar_->setToolButtonStyle(Qt::ToolButtonTextOnly);
    mainToolBar_->addActions(connectionPanel_->toolBarActions());
    mainToolBar_->addSeparator();
    mainToolBar_->addActions(jogPanel_->toolBarActions());
    mainToolBar_->addSeparator();
    mainToolBar_->addActions(gcodePanel_->toolBarActions());
    auto* spacer = new QWidget(mainToolBar_);
    spacer->setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Preferred);
    mainToolBar_->addWidget(spacer);
    mainToolBar_->addAction(estop_);
    if (auto* button = qobject_cast<QToolButton*>(mainToolBar_->widgetForAction(estop_))) {
        button->setObjectName(QStringLiteral("emergencyStopButton"));
        button->setStyleSheet(
            QStringLiteral("QToolButton { background: #c81e1e; color: white; font-weight: bold; padding: 6px 18px;"
                           " border: 2px solid #7a0f0f; border-radius: 4px; }"
                           "QToolButton:pressed { background: #8a1010; }"));
    }
}

void MainWindow::createStatusBar() {
    statusLabels_.connection = new QLabel(this);
    statusLabels_.state = new QLabel(this);
    statusLabels_.position = new QLabel(this);
    statusLabels_.alarm = new QLabel(this);
    statusLabels_.cursor = new QLabel(this);
    statusLabels_.connection->setObjectName(QStringLiteral("statusConnection"));
    statusLabels_.state->setObjectName(QStringLiteral("statusState"));
    statusLabels_.position->setObjectName(QStringLiteral("statusPosition"));
    statusLabels_.alarm->setObjectName(QStringLiteral("statusAlarm"));
    statusLabels_.position->setMinimumWidth(260);
    statusBar()->addPermanentWidget(statusLabels_.cursor);
    statusBar()->addPermanentWidget(statusLabels_.connection);
    statusBar()->addPermanentWidget(statusLabels_.state);
    statusBar()->addPermanentWidget(statusLabels_.position);
    statusBar()->addPermanentWidget(statusLabels_.alarm);
    connect(sketchPanel_->canvas(), &SketchCanvas::cursorMoved, this, [this](QPointF p) {
        statusLabels_.cursor->setText(tr("Cursor X %1 Y %2 mm").arg(p.x(), 0, 'f', 1).arg(p.y(), 0, 'f', 1));
    });
}

QString MainWindow::stateText(device::RobotState state) {
    switch (state) {
    case device::RobotState::Disconnected:
        return tr("Disconnected");
    case device::RobotState::Connecting:
        return tr("Connecting");
    case device::RobotState::Idle:
        return tr("Idle");
    case device::RobotState::Homing:
        return tr("Homing");
    case device::RobotState::Jogging:
        return tr("Jogging");
    case device::RobotState::Running:
        return tr("Running");
    case device::RobotState::Pausing:
        return tr("Pausing…");
    case device::RobotState::Paused:
        return tr("Paused");
    case device::RobotState::Alarm:
        return tr("Alarm");
    }
    return {};
}

void MainWindow::wireSession() {
    device::RobotSession* s = services_.session;
    connect(s, &device::RobotSession::stateChanged, this, &MainWindow::updateStatus);
    connect(s, &device::RobotSession::positionChanged, this, &MainWindow::updateStatus);
    connect(s, &device::RobotSession::alarmRaised, this, [this](const device::AlarmInfo& alarm) {
        alarm_ = alarm.text.isEmpty() ? alarm.code : tr("%1 (%2)").arg(alarm.code, alarm.text);
        updateStatus();
    });
    connect(s, &device::RobotSession::alarmCleared, this, [this] {
        alarm_.clear();
        updateStatus();
    });
    connect(s, &device::RobotSession::disconnected, this, [this](const QString& reason) {
        alarm_.clear();
        statusBar()->showMessage(tr("Disconnected: %1").arg(reason), 10000);
        updateStatus();
    });
    connect(s, &device::RobotSession::linkInterrupted, this, [this](const QString& reason) {
        statusBar()->showMessage(tr("Link interrupted (%1): reconnecting…").arg(reason), 10000);
    });
    // One line in the status bar (a refusal's list stays in the G-code panel); the next message
    // replaces it.
    connect(gcodePanel_, &GcodePanel::message, this,
            [this](const QString& text) { statusBar()->showMessage(text.section(QLatin1Char('\n'), 0, 0), 10000); });
}

void MainWindow::updateStatus() {
    const device::RobotSession* s = services_.session;
    const bool connected = s->state() != device::RobotState::Disconnected;
    statusLabels_.connection->setText(
        connected && s->transport() ? tr("Connected: %1").arg(s->transport()->description()) : tr("Disconnected"));
    QString state = tr("State: %1").arg(stateText(s->state()));
    if (connected && s->homed() == device::Homed::No)
        state += tr(" (not homed)");
    statusLabels_.state->setText(state);
    const device::RobotPosition& p = s->position();
    if (!connected)
        statusLabels_.position->setText(QString());
    else if (s->positionKnown())
        statusLabels_.position->setText(
            tr("X %1  Y %2  Z %3 mm").arg(p.xMm, 0, 'f', 2).arg(p.yMm, 0, 'f', 2).arg(p.zMm, 0, 'f', 2));
    else
        statusLabels_.position->setText(tr("Position unknown (not homed)"));
    const QString alarm =
        s->state() == device::RobotState::Alarm ? (alarm_.isEmpty() ? tr("alarm") : alarm_) : QString();
    statusLabels_.alarm->setText(alarm.isEmpty() ? QString() : tr("ALARM: %1").arg(alarm));
    statusLabels_.alarm->setStyleSheet(
        alarm.isEmpty() ? QString() : QStringLiteral("color: white; background: #c81e1e; padding: 1px 6px;"));
}

void MainWindow::updateTitle() {
    const QString sketch = sketchPath_.isEmpty() ? tr("untitled sketch") : QFileInfo(sketchPath_).fileName();
    setWindowTitle(tr("%1 — %2 — DeltaStudio").arg(sketch, QString::fromStdString(services_.profile.name)));
}

void MainWindow::restoreLayout() {
    defaultState_ = saveState(kLayoutVersion);
    QSettings settings;
    fitOnShow_ = !restoreGeometry(settings.value(settingsKey("window/geometry")).toByteArray());
    if (fitOnShow_)
        fitToScreen();
    restoreState(settings.value(settingsKey("window/state")).toByteArray(), kLayoutVersion);
}

void MainWindow::showEvent(QShowEvent* event) {
    QMainWindow::showEvent(event);
    // The first show knows the frame's size: fit again with it.
    if (fitOnShow_) {
        fitOnShow_ = false;
        fitToScreen();
    }
}

void MainWindow::closeEvent(QCloseEvent* event) {
    QSettings settings;
    settings.setValue(settingsKey("window/geometry"), saveGeometry());
    settings.setValue(settingsKey("window/state"), saveState(kLayoutVersion));
    connectionPanel_->saveSettings();
    if (!services_.profilePath.isEmpty())
        settings.setValue(settingsKey("robot/profile"), services_.profilePath);
    QMainWindow::closeEvent(event);
}

void MainWindow::newSketch() {
    Sketch blank = services_.sketch->sketch(); // the name and drawing options stay
    blank.shapes.clear();
    services_.sketch->reset(std::move(blank));
    sketchPath_.clear();
    updateTitle();
}

bool MainWindow::openSketchFile(const QString& path, bool quiet) {
    QString error;
    if (!loadSketchFile(*services_.sketch, path, &error)) {
        if (!quiet)
            QMessageBox::warning(this, tr("Open sketch"), error);
        statusBar()->showMessage(error, 10000);
        return false;
    }
    sketchPath_ = path;
    updateTitle();
    statusBar()->showMessage(tr("Opened %1").arg(path), 5000);
    return true;
}

bool MainWindow::saveSketchFile(const QString& path) {
    QString error;
    if (!writeSketchFile(*services_.sketch, path, &error)) {
        QMessageBox::warning(this, tr("Save sketch"), error);
        return false;
    }
    sketchPath_ = path;
    services_.sketch->undoStack()->setClean();
    updateTitle();
    statusBar()->showMessage(tr("Saved %1").arg(path), 5000);
    return true;
}

void MainWindow::openSketch() {
    const QString path = QFileDialog::getOpenFileName(this, tr("Open sketch"), QFileInfo(sketchPath_).path(),
                                                      tr("Sketches (*.dsketch *.json);;All files (*)"));
    if (!path.isEmpty())
        openSketchFile(path);
}

void MainWindow::saveSketch() {
    if (sketchPath_.isEmpty())
        saveSketchAs();
    else
        saveSketchFile(sketchPath_);
}

void MainWindow::saveSketchAs() {
    const QString path = saveFileName(this, tr("Save sketch"), sketchPath_, tr("Sketches (*.dsketch *.json)"));
    if (!path.isEmpty())
        saveSketchFile(path);
}

void MainWindow::importSvg() {
    const QString path = QFileDialog::getOpenFileName(this, tr("Import SVG"), QString(), tr("SVG drawings (*.svg)"));
    if (path.isEmpty())
        return;
    QString error;
    if (!importSvgFile(*services_.sketch, path, &error))
        QMessageBox::warning(this, tr("Import SVG"), error);
    else
        statusBar()->showMessage(tr("Imported %1").arg(path), 5000);
}

bool MainWindow::openGcodeFile(const QString& path, bool quiet) {
    QString error;
    if (!gcodePanel_->loadFile(path, &error)) {
        if (!quiet)
            QMessageBox::warning(this, tr("Open G-code"), error);
        statusBar()->showMessage(error, 10000);
        return false;
    }
    return true;
}

void MainWindow::openGcode() {
    const QString path = QFileDialog::getOpenFileName(this, tr("Open G-code"), QString(),
                                                      tr("G-code (*.gcode *.nc *.g);;All files (*)"));
    if (!path.isEmpty())
        openGcodeFile(path);
}

void MainWindow::saveGcode() {
    const QString path = saveFileName(this, tr("Save G-code"), QString(), tr("G-code (*.gcode)"));
    if (path.isEmpty())
        return;
    QString error;
    if (!gcodePanel_->saveFile(path, &error))
        QMessageBox::warning(this, tr("Save G-code"), error);
}

void MainWindow::showShortcuts() {
    QString rows;
    const auto add = [&rows](const QString& what, const QString& keys) {
        rows +=
            QStringLiteral("<tr><td>%1</td><td><b>%2</b></td></tr>").arg(what.toHtmlEscaped(), keys.toHtmlEscaped());
    };
    add(tr("Emergency stop (anywhere)"), tr("Esc, F12"));
    // The jog keys work on the jog pad only (click it first; its frame turns green): typing in
    // the editor, the console or the canvas never moves the robot.
    add(tr("Jog X / Y (jog pad focused; with Hold, while held)"), tr("Arrow keys"));
    add(tr("Jog Z up / down (jog pad focused)"), tr("Page Up / Page Down"));
    for (QAction* a : findChildren<QAction*>())
        if (!a->shortcut().isEmpty() && a != estop_)
            add(a->text().remove(QLatin1Char('&')), a->shortcut().toString(QKeySequence::NativeText));
    QMessageBox box(this);
    box.setWindowTitle(tr("Keyboard shortcuts"));
    box.setText(QStringLiteral("<table cellspacing='6'>%1</table>").arg(rows));
    box.exec();
}

void MainWindow::about() {
    QMessageBox::about(this, tr("About DeltaStudio"),
                       tr("<b>DeltaStudio %1</b><p>Sketch paths and send them to a three-column "
                          "linear delta robot, "
                          "jog and home it, tune its PID loops.</p>")
                           .arg(QApplication::applicationVersion()));
}

} // namespace delta::ui
