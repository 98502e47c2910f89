// The drawn-path dock in the window on the in-process simulated robot (the real firmware core and plant): a job run
// from the G-code panel is traced (Cap:TRACE) and judged when it finishes — the report panel shows the figures of
// the robot's own trace, its worst place names a drawing line of the job, and a click on it selects that line in
// the G-code editor.
#include "studio_window.h"

#include "ui/studio/docks.h"

#include "device/job_streamer.h"
#include "device/robot_session.h"
#include "ui/connection/connection_panel.h"
#include "ui/gcode/gcode_editor.h"
#include "ui/gcode/gcode_panel.h"
#include "ui/jog/jog_panel.h"
#include "ui/mainwindow/main_window.h"
#include "ui/report/contour_report_panel.h"

#include <QAction>
#include <QSettings>
#include <QStandardPaths>
#include <QTest>
#include <QTreeWidget>

using namespace delta;
using State = device::RobotState;

class TstTraceDock : public QObject {
    Q_OBJECT

private:
    StudioWindow studio_;

private slots:
    void initTestCase() {
        QStandardPaths::setTestModeEnabled(true);
        QSettings().clear();
        studio_.compose();
        ui::addTraceDock(*studio_.window);
        studio_.window->resize(1400, 900);
        studio_.window->show();
    }

    void aJobIsTracedAndJudged() {
        auto* report = studio_.window->findChild<ui::ContourReportPanel*>(QStringLiteral("contourReportPanel"));
        QVERIFY(report);
        QVERIFY(!report->traceWanted()); // not connected: no trace to offer
        studio_.window->connectionPanel()->toggleConnection();
        QVERIFY(QTest::qWaitFor([this] { return studio_.session->state() == State::Idle; }, 20000));
        QVERIFY(report->traceWanted());
        studio_.window->jogPanel()->homeAction()->trigger();
        QVERIFY(QTest::qWaitFor(
            [this] {
                return studio_.session->state() == State::Idle && studio_.session->homed() == device::Homed::Yes;
            },
            120000));
        // Lines 4 and 5 draw (pen at Z 0).
        const QString job =
            QStringLiteral("G90\nG0 X10 Y0 Z20 F3000\nG1 Z0 F600\nG1 X-10 Y0 F1200\nG1 X-10 Y10\nG0 Z20\n");
        studio_.window->gcodePanel()->setText(job);
        QVERIFY(studio_.window->gcodePanel()->runJob());
        QVERIFY(
            QTest::qWaitFor([&] { return report->figuresText().contains(QStringLiteral("While drawing")); }, 180000));
        const QString f = report->figuresText();
        qInfo("%s", qPrintable(f));
        QVERIFY2(f.contains(QStringLiteral(" lost")), qPrintable(f));
        QVERIFY(report->plotPoints() > 100);
        QTreeWidget* places = report->places();
        QVERIFY(places->topLevelItemCount() > 0);
        // A click on a drawing line's place selects it in the editor.
        QTreeWidgetItem* drawn = nullptr;
        for (int i = 0; i < places->topLevelItemCount() && !drawn; ++i)
            if (places->topLevelItem(i)->text(3).startsWith(QLatin1String("G1 X")))
                drawn = places->topLevelItem(i);
        QVERIFY(drawn);
        const int line = drawn->text(0).toInt();
        QVERIFY(line == 4 || line == 5);
        studio_.window->gcodePanel()->editor()->goToLine(1);
        places->scrollToItem(drawn);
        QTest::mouseClick(places->viewport(), Qt::LeftButton, {}, places->visualItemRect(drawn).center());
        QCOMPARE(studio_.window->gcodePanel()->editor()->textCursor().blockNumber() + 1, line);
    }

    void cleanupTestCase() { studio_.close(); }
};

QTEST_MAIN(TstTraceDock)
#include "tst_trace_dock.moc"
