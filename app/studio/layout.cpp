// The default arrangement of the docks: what a first start shows (View → Reset layout returns to it).
#include "app/studio/docks.h"

#include "ui/mainwindow/main_window.h"

#include <QDockWidget>
#include <QScrollArea>

namespace delta::studio {

void arrangeDocks(ui::MainWindow& window) {
    // PID tuning and calibration are tall: in a scroll area they do not force the window's
    // minimum height above the screen's.
    for (const char* id : {"pidDock", "calibrationDock"}) {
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
    for (const char* id : {"pidDock", "calibrationDock"}) {
        QDockWidget* d = window.dock(QString::fromLatin1(id));
        if (console && d)
            window.tabifyDockWidget(console, d);
    }
    if (console)
        console->raise();
    // The right area: the G-code editor above the 3D view, the 3D view the larger.
    QDockWidget* gcode = window.dock(QStringLiteral("gcodeDock"));
    QDockWidget* view3d = window.dock(QStringLiteral("view3dDock"));
    if (gcode && view3d) {
        window.splitDockWidget(gcode, view3d, Qt::Vertical);
        window.resizeDocks({gcode, view3d}, {380, 420}, Qt::Vertical);
        window.resizeDocks({gcode}, {560}, Qt::Horizontal);
    }
}

} // namespace delta::studio
