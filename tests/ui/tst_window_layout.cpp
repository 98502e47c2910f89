// The default window (every dock of the application, first start) laid out on laptop and desktop
// screens: 1280×720, 1366×768 and 1920×1080 (offscreen platform screens of those sizes, from a
// configfile written before the application starts). On each: the window fits the screen, every
// visible control lies inside the window and inside its dock, no two visible controls overlap, the
// emergency stop is visible; and the same after a refused run with 50 problems and a long jog
// refusal, with the window's size unchanged.
#include "studio_window.h"

#include "ui/studio/docks.h"

#include "device/job_streamer.h"
#include "device/pid_tuning.h"
#include "device/robot_session.h"
#include "ui/calibration/calibration_panel.h"
#include "ui/connection/connection_panel.h"
#include "ui/gcode/gcode_panel.h"
#include "ui/jog/jog_panel.h"
#include "ui/mainwindow/main_window.h"
#include "ui/pid/pid_panel.h"
#include "ui/sketch/sketch_document.h"
#include "ui/sketch/sketch_model.h"

#include <QAbstractButton>
#include <QAbstractItemView>
#include <QAbstractSlider>
#include <QAbstractSpinBox>
#include <QApplication>
#include <QChart>
#include <QChartView>
#include <QComboBox>
#include <QDir>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QGraphicsView>
#include <QLabel>
#include <QLayout>
#include <QLineEdit>
#include <QListWidget>
#include <QMainWindow>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QScreen>
#include <QScrollBar>
#include <QSettings>
#include <QSignalSpy>
#include <QSpinBox>
#include <QStandardPaths>
#include <QTabBar>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QTest>
#include <QTextEdit>

using namespace delta;
using State = device::RobotState;

namespace {

// What a user reads or operates. Containers (plain widgets, group boxes, scroll areas, splitters)
// are not controls; the parts of a composite control (a spin box's line edit, a tab bar's scroll
// buttons) belong to it.
bool isControl(const QWidget* w) {
    if (const auto* label = qobject_cast<const QLabel*>(w))
        return !label->text().isEmpty() || !label->pixmap().isNull();
    return qobject_cast<const QAbstractButton*>(w) || qobject_cast<const QAbstractSpinBox*>(w) ||
           qobject_cast<const QComboBox*>(w) || qobject_cast<const QAbstractSlider*>(w) ||
           qobject_cast<const QLineEdit*>(w) || qobject_cast<const QAbstractItemView*>(w) ||
           qobject_cast<const QPlainTextEdit*>(w) || qobject_cast<const QTextEdit*>(w) ||
           qobject_cast<const QGraphicsView*>(w) || qobject_cast<const QProgressBar*>(w) ||
           qobject_cast<const QTabBar*>(w);
}

bool insideComposite(const QWidget* w, const QWidget* top) {
    for (const QWidget* p = w->parentWidget(); p && p != top; p = p->parentWidget()) {
        if (qobject_cast<const QAbstractSpinBox*>(p) || qobject_cast<const QComboBox*>(p) ||
            qobject_cast<const QTabBar*>(p))
            return true;
    }
    return false;
}

struct Control {
    QWidget* widget;
    QRect rect; // in window coordinates, clipped by the viewports of the scroll areas it lies in
    QDockWidget* dock;
};

QString describe(const QWidget* w) {
    QString text;
    if (const auto* b = qobject_cast<const QAbstractButton*>(w))
        text = b->text();
    else if (const auto* l = qobject_cast<const QLabel*>(w))
        text = l->text().left(40);
    QStringList chain;
    for (const QWidget* p = w; p; p = p->parentWidget())
        if (!p->objectName().isEmpty()) {
            chain << p->objectName();
            if (chain.size() == 2)
                break;
        }
    return QStringLiteral("%1 '%2' [%3]")
        .arg(QString::fromLatin1(w->metaObject()->className()), text, chain.join(QLatin1Char('<')));
}

QString rectText(const QRect& r) {
    return QStringLiteral("%1,%2 %3x%4").arg(r.x()).arg(r.y()).arg(r.width()).arg(r.height());
}

std::vector<Control> visibleControls(QWidget* window) {
    std::vector<Control> out;
    for (QWidget* w : window->findChildren<QWidget*>()) {
        if (!w->isVisible() || w->window() != window || !isControl(w) || insideComposite(w, window))
            continue;
        QRect r(w->mapTo(window, QPoint(0, 0)), w->size());
        QDockWidget* dock = nullptr;
        for (QWidget* p = w->parentWidget(); p && p != window; p = p->parentWidget()) {
            if (auto* area = qobject_cast<QAbstractScrollArea*>(p->parentWidget()); area && area->viewport() == p)
                r &= QRect(p->mapTo(window, QPoint(0, 0)), p->size());
            if (!dock)
                dock = qobject_cast<QDockWidget*>(p);
        }
        if (r.isEmpty())
            continue; // scrolled out of sight or collapsed
        // A dock behind another in a tab group is parked outside the window: not on screen.
        if (dock &&
            !QRect(QPoint(0, 0), window->size()).intersects(QRect(dock->mapTo(window, QPoint(0, 0)), dock->size())))
            continue;
        out.push_back({w, r, dock});
    }
    return out;
}

// The part of `w` a user sees (window coordinates): clipped by every ancestor, scroll areas'
// viewports included.
QRect shownRect(const QWidget* w) {
    const QWidget* window = w->window();
    QRect r(w->mapTo(window, QPoint(0, 0)), w->size());
    for (const QWidget* p = w->parentWidget(); p; p = p->parentWidget())
        r &= QRect(p->mapTo(window, QPoint(0, 0)), p->size());
    return r;
}

// Visible whole: nothing of it scrolled away, clipped or hidden.
QString notFullyShown(const QWidget* w) {
    if (!w->isVisible())
        return describe(w) + QStringLiteral(" is hidden");
    const QRect full(w->mapTo(w->window(), QPoint(0, 0)), w->size());
    if (shownRect(w) != full)
        return QStringLiteral("%1: only %2 of %3 shown").arg(describe(w), rectText(shownRect(w)), rectText(full));
    return {};
}

bool isAncestor(const QWidget* a, const QWidget* b) {
    for (const QWidget* p = b->parentWidget(); p; p = p->parentWidget())
        if (p == a)
            return true;
    return false;
}

// Every failure of the layout rules, one line each (empty: the layout is sound).
QStringList layoutProblems(QWidget* window, QScreen* screen) {
    QStringList problems;
    const QRect avail = screen->availableGeometry();
    if (!avail.contains(window->frameGeometry()))
        problems << QStringLiteral("window %1 is not inside the screen %2")
                        .arg(rectText(window->frameGeometry()), rectText(avail));
    const QSize minimum = window->minimumSizeHint().expandedTo(window->minimumSize());
    if (minimum.width() > 1024 || minimum.height() > 600) {
        QStringList parts;
        const auto add = [&parts](const QWidget* w) {
            if (w && w->isVisible())
                parts << QStringLiteral("%1 %2x%3")
                             .arg(w->objectName())
                             .arg(w->minimumSizeHint().width())
                             .arg(w->minimumSizeHint().height());
        };
        for (const QDockWidget* d : window->findChildren<QDockWidget*>())
            add(d);
        if (auto* mw = qobject_cast<QMainWindow*>(window))
            add(mw->centralWidget());
        problems << QStringLiteral("minimum size %1x%2 is above 1024x600 (%3)")
                        .arg(minimum.width())
                        .arg(minimum.height())
                        .arg(parts.join(QStringLiteral(", ")));
    }
    const QRect inside(QPoint(0, 0), window->size());
    const std::vector<Control> controls = visibleControls(window);
    for (const Control& c : controls) {
        if (!inside.contains(c.rect))
            problems << QStringLiteral("%1 at %2 is outside the window").arg(describe(c.widget), rectText(c.rect));
        if (c.dock) {
            const QRect dockRect(c.dock->mapTo(window, QPoint(0, 0)), c.dock->size());
            if (!dockRect.contains(c.rect))
                problems << QStringLiteral("%1 at %2 is outside its dock %3 at %4")
                                .arg(describe(c.widget), rectText(c.rect), c.dock->objectName(), rectText(dockRect));
        }
    }
    for (std::size_t i = 0; i < controls.size(); ++i)
        for (std::size_t j = i + 1; j < controls.size(); ++j) {
            const Control& a = controls[i];
            const Control& b = controls[j];
            if (a.rect.intersects(b.rect) && !isAncestor(a.widget, b.widget) && !isAncestor(b.widget, a.widget))
                problems << QStringLiteral("%1 at %2 overlaps %3 at %4")
                                .arg(describe(a.widget), rectText(a.rect), describe(b.widget), rectText(b.rect));
        }
    return problems;
}

QString firstFew(const QStringList& problems) {
    return QStringLiteral("%1 problem(s):\n  %2")
        .arg(problems.size())
        .arg(problems.mid(0, 12).join(QStringLiteral("\n  ")));
}

} // namespace

class TstWindowLayout : public QObject {
    Q_OBJECT

private:
    StudioWindow studio_;

    static QScreen* screenOfSize(const QSize& size) {
        for (QScreen* s : QGuiApplication::screens())
            if (s->geometry().size() == size)
                return s;
        return nullptr;
    }

    // The window as deltastudio composes it on a first start, opened on `screen`.
    void openWindow(QScreen* screen) {
        studio_.close();
        QSettings().clear();
        studio_.compose();
        studio_.window->setScreen(screen);
        studio_.window->move(screen->availableGeometry().topLeft());
        ui::addDefaultDocks(*studio_.window);
        studio_.window->restoreLayout();
        if (const QString example = ui::exampleSketchPath(); !example.isEmpty())
            studio_.window->openSketchFile(example, true);
        studio_.window->show();
        QVERIFY(QTest::qWaitForWindowExposed(studio_.window.get()));
        settle();
    }

    // DELTA_LAYOUT_SHOTS=<dir>: the window as laid out, for a person to look at.
    void saveShot(const QString& what) {
        const QString dir = qEnvironmentVariable("DELTA_LAYOUT_SHOTS");
        if (dir.isEmpty())
            return;
        QDir().mkpath(dir);
        studio_.window->grab().save(QDir(dir).filePath(QStringLiteral("%1-%2x%3.png")
                                                           .arg(what)
                                                           .arg(studio_.window->screen()->size().width())
                                                           .arg(studio_.window->screen()->size().height())));
    }

    void settle() {
        for (int i = 0; i < 5; ++i) {
            QApplication::processEvents();
            if (studio_.window->layout())
                studio_.window->layout()->activate();
            QTest::qWait(20);
        }
    }

private slots:
    void initTestCase() {
        QStandardPaths::setTestModeEnabled(true);
        QCOMPARE(QGuiApplication::platformName(), QStringLiteral("offscreen"));
        for (const QSize s : {QSize(1280, 720), QSize(1366, 768), QSize(1920, 1080)})
            QVERIFY2(screenOfSize(s),
                     qPrintable(QStringLiteral("no %1x%2 offscreen screen").arg(s.width()).arg(s.height())));
    }

    void cleanup() { studio_.close(); }

    void defaultWindowFitsTheScreen_data() {
        QTest::addColumn<QSize>("screenSize");
        QTest::newRow("1280x720") << QSize(1280, 720);
        QTest::newRow("1366x768") << QSize(1366, 768);
        QTest::newRow("1920x1080") << QSize(1920, 1080);
    }

    void defaultWindowFitsTheScreen() {
        QFETCH(QSize, screenSize);
        QScreen* screen = screenOfSize(screenSize);
        QVERIFY(screen);
        openWindow(screen);
        QCOMPARE(studio_.window->screen(), screen);
        auto* estop = studio_.window->findChild<QWidget*>(QStringLiteral("emergencyStopButton"));
        QVERIFY(estop);
        QVERIFY(estop->isVisible());
        QVERIFY(QRect(QPoint(0, 0), studio_.window->size())
                    .contains(QRect(estop->mapTo(studio_.window.get(), QPoint(0, 0)), estop->size())));
        saveShot(QStringLiteral("default"));
        const QStringList problems = layoutProblems(studio_.window.get(), screen);
        QVERIFY2(problems.isEmpty(), qPrintable(firstFew(problems)));
    }

    void messagesDoNotChangeTheWindow_data() { defaultWindowFitsTheScreen_data(); }

    void messagesDoNotChangeTheWindow() {
        QFETCH(QSize, screenSize);
        QScreen* screen = screenOfSize(screenSize);
        QVERIFY(screen);
        openWindow(screen);
        const QSize before = studio_.window->size();
        studio_.window->connectionPanel()->toggleConnection();
        QVERIFY(QTest::qWaitFor([this] { return studio_.session->state() == State::Idle; }, 20000));
        settle();
        QCOMPARE(studio_.window->size(), before);

        // A job with 50 moves far outside the workspace: refused before anything is sent.
        QString job = QStringLiteral("G90\nG1 X0 Y0 Z100 F600\n");
        for (int i = 0; i < 50; ++i)
            job += QStringLiteral("G1 X%1 Y%2 Z100\n").arg(400 + i).arg(i % 2 ? 300 : -300);
        ui::GcodePanel* gp = studio_.window->gcodePanel();
        gp->setText(job);
        QVERIFY(!gp->runJob());
        QVERIFY(studio_.streamer->lastCheck().problemCount >= 50);
        QVERIFY(gp->errorList()->count() >= 10);
        // A long refusal in the jog panel (four lines' worth at the dock's width).
        emit studio_.session->commandFailed(
            QStringLiteral("G1"),
            QStringLiteral("cannot jog: column B: the link would be too flat for its joint at "
                           "X 120.00 Y -85.00 Z 40.00 mm (angle 3.2° below the 10° the profile "
                           "allows); column C: the runner would pass its lower end stop by 12.4 "
                           "mm; try a smaller step or move towards the centre of the workspace"),
            device::RobotOperation::Jog);
        QVERIFY(studio_.window->jogPanel()->lastMessage().size() > 200);
        settle();
        saveShot(QStringLiteral("messages"));
        QCOMPARE(studio_.window->size(), before);
        const QStringList problems = layoutProblems(studio_.window.get(), screen);
        QVERIFY2(problems.isEmpty(), qPrintable(firstFew(problems)));
        QVERIFY(studio_.window->findChild<QWidget*>(QStringLiteral("emergencyStopButton"))->isVisible());
    }

    void pidTuningIsUsableDocked_data() {
        QTest::addColumn<QSize>("screenSize");
        QTest::newRow("1366x768") << QSize(1366, 768);
        QTest::newRow("1920x1080") << QSize(1920, 1080);
    }

    // Every gain box, the step and autotune controls and the step response plot at a useful
    // height, together, in the docked tab; a click on an autotune rule applies its gains, and the
    // rules' Apply buttons lie inside the table.
    void pidTuningIsUsableDocked() {
        QFETCH(QSize, screenSize);
        QScreen* screen = screenOfSize(screenSize);
        QVERIFY(screen);
        openWindow(screen);
        QDockWidget* dock = studio_.window->dock(QStringLiteral("pidDock"));
        QVERIFY(dock);
        dock->raise();
        settle();
        QVERIFY(!dock->isFloating());
        QStringList problems = layoutProblems(studio_.window.get(), screen);
        auto* pid = studio_.window->findChild<ui::PidPanel*>(QStringLiteral("pidPanel"));
        QVERIFY(pid);
        QList<QWidget*> needed;
        for (QDoubleSpinBox* b : pid->findChildren<QDoubleSpinBox*>())
            needed << b; // Kp, Ki, Kd
        QCOMPARE(needed.size(), 3);
        for (QSpinBox* b : pid->findChildren<QSpinBox*>())
            needed << b; // step size and duration, relay h, hysteresis, cycles
        QCOMPARE(needed.size(), 8);
        needed << pid->applyButton() << pid->stepButton() << pid->autotuneButton() << pid->backendBox();
        for (QWidget* w : needed)
            if (const QString why = notFullyShown(w); !why.isEmpty())
                problems << why;
        const auto* response = qobject_cast<QChartView*>(pid->responseChart()->scene()->views().value(0));
        QVERIFY(response);
        if (!notFullyShown(response).isEmpty() || response->height() < 180 || response->width() < 300)
            problems << QStringLiteral("the step response plot is %1x%2 (%3)")
                            .arg(response->width())
                            .arg(response->height())
                            .arg(notFullyShown(response));
        saveShot(QStringLiteral("pid"));
        QVERIFY2(problems.isEmpty(), qPrintable(firstFew(problems)));

        // Autotune on the plant model (offline: nothing is connected), then a click on a rule.
        auto* offline = pid->findChild<device::OfflinePidTuning*>(QStringLiteral("offlinePidTuning"));
        QVERIFY(offline);
        QCOMPARE(pid->currentBackend(), offline);
        offline->setReplaySpeed(16);
        QSignalSpy done(pid, &ui::PidPanel::autotuneDone);
        QTest::mouseClick(pid->autotuneButton(), Qt::LeftButton);
        QVERIFY(done.count() == 1 || done.wait(60000));
        settle();
        QTableWidget* rules = pid->suggestionTable();
        QVERIFY(rules->isVisible());
        QCOMPARE(rules->rowCount(), int(pid->suggestions().size()));
        const QRect viewport(QPoint(0, 0), rules->viewport()->size());
        for (int row = 0; row < rules->rowCount(); ++row) {
            QWidget* apply = rules->cellWidget(row, 4);
            QVERIFY(apply);
            const QRect r(apply->mapTo(rules->viewport(), QPoint(0, 0)), apply->size());
            if (row < 2 || viewport.intersects(r)) // the first rows show without scrolling
                QVERIFY2(viewport.contains(r), qPrintable(QStringLiteral("Apply of row %1 at %2, table viewport %3")
                                                              .arg(row)
                                                              .arg(rectText(r), rectText(viewport))));
        }
        saveShot(QStringLiteral("pid-autotune"));
        for (int row : {2, 1}) {
            QTableWidgetItem* rule = rules->item(row, 0);
            QVERIFY(rule);
            QTest::mouseClick(rules->viewport(), Qt::LeftButton, {}, rules->visualItemRect(rule).center());
            const control::PidGains want = pid->suggestions()[std::size_t(row)].gains;
            QVERIFY2(std::abs(pid->editedGains().kp - want.kp) < 1e-4 &&
                         std::abs(pid->editedGains().ki - want.ki) < 1e-3,
                     qPrintable(QStringLiteral("row %1: Kp %2 Ki %3, the rule says Kp %4 Ki %5")
                                    .arg(row)
                                    .arg(pid->editedGains().kp)
                                    .arg(pid->editedGains().ki)
                                    .arg(want.kp)
                                    .arg(want.ki)));
        }
    }

    void calibrationIsUsableDocked() {
        QScreen* screen = screenOfSize(QSize(1366, 768));
        QVERIFY(screen);
        openWindow(screen);
        QDockWidget* dock = studio_.window->dock(QStringLiteral("calibrationDock"));
        QVERIFY(dock);
        dock->raise();
        settle();
        QStringList problems = layoutProblems(studio_.window.get(), screen);
        auto* calib = studio_.window->findChild<ui::CalibrationPanel*>(QStringLiteral("calibrationPanel"));
        QVERIFY(calib);
        for (QWidget* w : std::initializer_list<QWidget*>{calib->runButton(), calib->calibrateButton()})
            if (const QString why = notFullyShown(w); !why.isEmpty())
                problems << why;
        for (QTableWidget* t : {calib->targetTable(), calib->resultTable()})
            if (!notFullyShown(t).isEmpty() || t->height() < 120)
                problems << QStringLiteral("%1 is %2x%3 %4")
                                .arg(describe(t))
                                .arg(t->width())
                                .arg(t->height())
                                .arg(notFullyShown(t));
        const auto* xy = qobject_cast<QChartView*>(calib->xyChart()->scene()->views().value(0));
        QVERIFY(xy);
        if (!notFullyShown(xy).isEmpty() || xy->height() < 140)
            problems
                << QStringLiteral("the XY plot is %1x%2 %3").arg(xy->width()).arg(xy->height()).arg(notFullyShown(xy));
        saveShot(QStringLiteral("calibration"));
        QVERIFY2(problems.isEmpty(), qPrintable(firstFew(problems)));
    }
};

// The offscreen platform with three screens side by side (Qt's offscreen "configfile" option),
// set before the application exists.
int main(int argc, char** argv) {
    QTemporaryDir dir;
    const QString config = QDir(dir.path()).filePath(QStringLiteral("screens.json"));
    {
        QFile f(config);
        if (!f.open(QIODevice::WriteOnly))
            return 2;
        f.write(R"({"screens": [
 {"name": "laptop-720", "x": 0, "y": 0, "width": 1280, "height": 720, "logicalDpi": 96, "logicalBaseDpi": 96, "dpr": 1},
 {"name": "laptop-768", "x": 1280, "y": 0, "width": 1366, "height": 768, "logicalDpi": 96, "logicalBaseDpi": 96, "dpr": 1},
 {"name": "desktop-1080", "x": 2646, "y": 0, "width": 1920, "height": 1080, "logicalDpi": 96, "logicalBaseDpi": 96, "dpr": 1}
]})");
    }
    qputenv("QT_QPA_PLATFORM", QByteArray("offscreen:configfile=") + config.toLocal8Bit());
    QApplication app(argc, argv);
    TstWindowLayout test;
    return QTest::qExec(&test, argc, argv);
}

#include "tst_window_layout.moc"
