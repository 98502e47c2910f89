// The contour report panel (ui/report/contour_report_panel.h) on a trace of known answers: a 20 mm square traced
// 0.3 mm above the paper with one sample 0.5 mm off line 3 — the figures shown are those numbers (every commanded
// point missed by 0.3 mm), the worst place is line 3 with its G-code, the plot has one point a sample, and a click
// on the place selects line 3 in the G-code editor.
#include "core/analysis/contour_error.h"
#include "core/program/gcode_parser.h"
#include "ui/gcode/gcode_editor.h"
#include "ui/report/contour_report_panel.h"

#include <QSignalSpy>
#include <QTreeWidget>
#include <QtTest>

#include <cmath>

using namespace delta;

class TstContourReport : public QObject {
    Q_OBJECT
private slots:
    void showsTheFiguresAndSelectsTheLine();
    void aMessageInsteadOfAReport();
};

namespace {

const char* kSquare = "G1 X20 Y0 F600\nG1 X20 Y20\nG1 X0 Y20\nG1 X0 Y0\n";

std::vector<TraceSample> liftedSquare() {
    const Eigen::Vector3d corners[5] = {{0, 0, 0}, {20, 0, 0}, {20, 20, 0}, {0, 20, 0}, {0, 0, 0}};
    std::vector<TraceSample> out;
    double t = 0;
    for (int s = 0; s < 4; ++s)
        for (int k = 0; k < 100; ++k) {
            Eigen::Vector3d p = corners[s] + (corners[s + 1] - corners[s]) * (k / 100.0) + Eigen::Vector3d(0, 0, 0.3);
            if (s == 2 && k == 50)
                p.y() += 0.5; // off line 3 (G1 X0 Y20) outwards: sqrt(0.5² + 0.3²) = 0.5831 mm
            out.push_back({t, p});
            t += 0.01;
        }
    return out;
}

} // namespace

void TstContourReport::showsTheFiguresAndSelectsTheLine() {
    GcodeOptions o;
    o.startMm = Eigen::Vector3d(0, 0, 0);
    const GcodeParse parse = parseGcode(kSquare, o);
    QVERIFY(parse.ok());
    const std::vector<TraceSample> trace = liftedSquare();
    const ContourResult r = contourError(parse.program, trace);
    QVERIFY(r.ok());

    ui::ContourReportPanel panel;
    ui::GcodeEditor editor;
    editor.setPlainText(QString::fromLatin1(kSquare));
    connect(&panel, &ui::ContourReportPanel::lineActivated, &editor, [&editor](int line) { editor.goToLine(line); });
    panel.setReport(*r.report, trace, QString::fromLatin1(kSquare).split('\n'), QStringLiteral("400 samples, 0 lost"));
    panel.resize(700, 500);
    panel.show();
    QVERIFY(QTest::qWaitForWindowExposed(&panel));

    const QString f = panel.figuresText();
    QVERIFY2(f.contains(QStringLiteral("<b>While drawing:</b> RMS ")), qPrintable(f));
    QVERIFY2(f.contains(QStringLiteral("p95 0.3 mm, max 0.5831 mm")), qPrintable(f));
    // 0.3 mm above the paper: none of the 5 commanded points is reached within 0.1 mm.
    QVERIFY2(f.contains(QStringLiteral("<b>Corners cut</b> (never reached within 0.1 mm): 5")), qPrintable(f));
    QVERIFY2(f.contains(QStringLiteral("<b>Job time:</b> 3.99 s; 400 samples, 0 lost")), qPrintable(f));
    QCOMPARE(panel.plotPoints(), 400);

    QTreeWidget* places = panel.places();
    QCOMPARE(places->topLevelItemCount(), 4 + 5); // one worst place per line, then the points cut
    QCOMPARE(places->topLevelItem(4)->text(1), QStringLiteral("cut: 0.3 mm"));
    QTreeWidgetItem* worst = places->topLevelItem(0);
    QCOMPARE(worst->text(0), QStringLiteral("3"));
    QCOMPARE(worst->text(1), QStringLiteral("0.5831 mm"));
    QCOMPARE(worst->text(3), QStringLiteral("G1 X0 Y20"));

    // A click on the worst place selects its line in the editor.
    editor.goToLine(1);
    QSignalSpy clicked(&panel, &ui::ContourReportPanel::lineActivated);
    places->scrollToItem(worst);
    const QRect rect = places->visualItemRect(worst);
    QTest::mouseClick(places->viewport(), Qt::LeftButton, {}, rect.center());
    QCOMPARE(clicked.count(), 1);
    QCOMPARE(clicked.first().first().toInt(), 3);
    QCOMPARE(editor.textCursor().blockNumber() + 1, 3);
}

void TstContourReport::aMessageInsteadOfAReport() {
    ui::ContourReportPanel panel;
    panel.setMessage(QStringLiteral("No report for this job: no sample with a known position"));
    QCOMPARE(panel.figuresText(), QStringLiteral("No report for this job: no sample with a known position"));
    QCOMPARE(panel.places()->topLevelItemCount(), 0);
    QCOMPARE(panel.plotPoints(), 0);
    QVERIFY(panel.traceWanted());
    panel.setTraceAvailable(false, QStringLiteral("The firmware has no trace (Cap:TRACE)"));
    QVERIFY(!panel.traceWanted());
}

QTEST_MAIN(TstContourReport)
#include "tst_contour_report.moc"
