// The default arrangement of the docks: what a first start shows (View → Reset layout returns to it).
#include "ui/studio/docks.h"

#include "ui/mainwindow/main_window.h"

#include <QDockWidget>
#include <QScrollArea>

#include <algorithm>

namespace delta::ui {

void arrangeDocks(MainWindow& window) {
    // PID tuning and calibration are tall: in a scroll area they do not force the window's
    // minimum height above the screen's.
    for (const char* id : {"pidDock", "calibrationDock", "traceDock"}) {
        QDockWidget* d = window.dock(QString::fromLatin1(id));
        if (!d || !d->widget())
            continue;
        auto* scroll = new QScrollArea(d);
        scroll->setObjectName(QString::fromLatin1(id) + QStringLiteral("Scroll"));
        scroll->setFrameShape(QFrame::NoFrame);
        scroll->setWidgetResizable(true);
        scroll->setWidget(d->widget());
        d->setWidget(scroll);
    }
    // The bottom area holds one panel at a time (tabs): the console in front, PID tuning and
    // calibration behind it, so the window fits a 1600×1000 screen.
    QDockWidget* console = window.dock(QStringLiteral("consoleDock"));
    for (const char* id : {"pidDock", "calibrationDock", "traceDock"}) {
        QDockWidget* d = window.dock(QString::fromLatin1(id));
        if (console && d)
            window.tabifyDockWidget(console, d);
    }
    if (console)
        console->raise();
    // The left column (connection, jog) runs down to the status bar: on a laptop the jog pad
    // and the bottom tabs both get the height they need; the bottom tabs span the rest.
    window.setCorner(Qt::BottomLeftCorner, Qt::LeftDockWidgetArea);
    // Sizes in proportion to the window fitted to its screen: the bottom tabs 40 % of the height
    // below the tool bar (PID tuning and calibration need ~220 px), the G-code editor and the 3D
    // view share the rest of the right column.
    window.fitToScreen();
    const int h = window.height() - 90; // menu, tool bar and status bar
    const int w = window.width();
    const int bottom = std::max(230, h * 40 / 100);
    QDockWidget* conn = window.dock(QStringLiteral("connectionDock"));
    QDockWidget* jog = window.dock(QStringLiteral("jogDock"));
    if (conn && jog) {
        // The connection panel at its natural height, the jog panel below it.
        const auto* scroll = qobject_cast<QScrollArea*>(conn->widget());
        const int connH = (scroll && scroll->widget() ? scroll->widget()->sizeHint().height() : 170) + 8;
        window.resizeDocks({conn, jog}, {connH, h - connH}, Qt::Vertical);
    }
    // The right column: the G-code editor above the 3D view; below ~900 px of screen height the
    // two would each be too short to use, so the 3D view is a tab behind the G-code there.
    QDockWidget* gcode = window.dock(QStringLiteral("gcodeDock"));
    QDockWidget* view3d = window.dock(QStringLiteral("view3dDock"));
    if (gcode && view3d) {
        if (h < 780) {
            window.tabifyDockWidget(gcode, view3d);
            gcode->raise();
        } else {
            window.splitDockWidget(gcode, view3d, Qt::Vertical);
            const int right = h - bottom;
            window.resizeDocks({gcode, view3d}, {right / 2, right / 2}, Qt::Vertical);
        }
        window.resizeDocks({gcode}, {std::clamp(w * 30 / 100, 360, 600)}, Qt::Horizontal);
    }
    if (console)
        window.resizeDocks({console}, {bottom}, Qt::Vertical);
}

void addDefaultDocks(MainWindow& window) {
    addView3dDock(window);
    addTraceDock(window);
    addPidDock(window);
    addCalibrationDock(window);
    arrangeDocks(window);
}

} // namespace delta::ui
