// Tests of the PID panel on the plant model (offscreen): gains, two overlaid step runs with metrics, CSV/PNG export,
// autotune and one-click apply.
#include "device/pid_tuning.h"
#include "ui/pid/pid_panel.h"

#include <QtTest>

#include <QChart>
#include <QDoubleSpinBox>
#include <QLegendMarker>
#include <QLineSeries>
#include <QPushButton>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTemporaryDir>

using namespace delta;
using delta::device::OfflinePidTuning;
using delta::ui::PidPanel;

class TstPidPanel : public QObject {
    Q_OBJECT
private slots:
    void twoRunsOverlaid();
    void exportCsvAndPng();
    void autotuneSuggestsAndApplies();
    void runsArePerColumn();
    void runKeepsTheGainsItStartedWith();
    void gainsAreUnknownUntilReported();
};

namespace {
void runStepWith(PidPanel& panel, const control::PidGains& g) {
    QSignalSpy spy(&panel, &PidPanel::runAdded);
    panel.setEditedGains(g);
    QTest::mouseClick(panel.stepButton(), Qt::LeftButton);
    QVERIFY(spy.wait(20000));
}
} // namespace

void TstPidPanel::gainsAreUnknownUntilReported() {
    // No gains were read yet: the boxes say so ("—"), nothing is applied or run with made-up zeros.
    PidPanel panel;
    const auto boxes = panel.findChildren<QDoubleSpinBox*>();
    QVERIFY(boxes.size() >= 3);
    QVERIFY(panel.editedGains().kp < 0 && panel.editedGains().ki < 0 && panel.editedGains().kd < 0);
    QCOMPARE(boxes[0]->text(), QStringLiteral("—"));
    OfflinePidTuning backend;
    QSignalSpy runs(&panel, &PidPanel::runAdded);
    QSignalSpy status(&panel, &PidPanel::status);
    panel.addBackend(&backend);
    panel.setEditedGains({-1, -1, -1}); // as if the backend had not answered yet
    QTest::mouseClick(panel.stepButton(), Qt::LeftButton);
    QVERIFY(!status.isEmpty());
    QVERIFY2(status.last().at(0).toString().contains(QLatin1String("not been read")),
             qPrintable(status.last().at(0).toString()));
    // Once the backend reports them they are shown.
    QTRY_VERIFY_WITH_TIMEOUT(panel.editedGains().kp >= 0, 2000);
    QVERIFY(panel.editedGains().ki >= 0 && panel.editedGains().kd >= 0);
    QTest::qWait(100);
    QVERIFY(runs.isEmpty());
}

void TstPidPanel::runKeepsTheGainsItStartedWith() {
    // Gains edited while a step runs belong to the next run, not to the one running.
    OfflinePidTuning backend;
    PidPanel panel;
    panel.addBackend(&backend);
    QSignalSpy spy(&panel, &PidPanel::runAdded);
    panel.setEditedGains({0.7, 0.002, 0.25});
    QTest::mouseClick(panel.stepButton(), Qt::LeftButton);
    QVERIFY(!panel.stepButton()->isEnabled()); // still running
    panel.setEditedGains({3.0, 9.0, 0.5});
    QVERIFY(spy.wait(20000));
    QCOMPARE(panel.runs().size(), std::size_t(1));
    QCOMPARE(panel.runs()[0].gains, (control::PidGains{0.7, 0.002, 0.25}));
    QVERIFY2(panel.runs()[0].label.contains(QStringLiteral("Kp 0.7 Ki 0.002 Kd 0.25")),
             qPrintable(panel.runs()[0].label));
}

void TstPidPanel::twoRunsOverlaid() {
    OfflinePidTuning backend;
    PidPanel panel;
    panel.addBackend(&backend);
    panel.resize(1200, 800);
    panel.show();
    panel.setColumn(1);
    runStepWith(panel, {0.5, 0.001, 0.3});
    runStepWith(panel, {1.2, 4.0, 0.02});
    QCOMPARE(panel.runs().size(), std::size_t(2));
    // The backend ran each step with the gains that were in the boxes.
    QCOMPARE(panel.runs()[0].gains, (control::PidGains{0.5, 0.001, 0.3}));
    QCOMPARE(panel.runs()[1].gains, (control::PidGains{1.2, 4.0, 0.02}));
    // Both runs plotted: position and set point per run; legend names carry the gains.
    const auto series = panel.responseChart()->series();
    QCOMPARE(series.size(), 4);
    QStringList visibleLegend;
    for (QLegendMarker* m : panel.responseChart()->legend()->markers()) {
        if (m->label() == QStringLiteral("set point"))
            QVERIFY(!m->isVisible()); // one legend entry per run
        else
            visibleLegend << m->label();
    }
    QCOMPARE(visibleLegend.size(), 2);
    QVERIFY(visibleLegend[0].contains(QStringLiteral("Kp 0.5 Ki 0.001 Kd 0.3")));
    QVERIFY(visibleLegend[1].contains(QStringLiteral("Kp 1.2 Ki 4 Kd 0.02")));
    QCOMPARE(panel.controlChart()->series().size(), 4); // error and output per run
    // The plotted position is the record.
    auto* pos = qobject_cast<QLineSeries*>(series[2]);
    QVERIFY(pos);
    const auto& rec = panel.runs()[1].record;
    QCOMPARE(qsizetype(rec.size()), pos->count());
    QCOMPARE(pos->at(pos->count() - 1).y(), rec.position.back());
    // Metrics per run, equal to core's metrics of the record.
    QCOMPARE(panel.metricsTable()->rowCount(), 2);
    const auto m = control::stepMetrics(rec);
    QVERIFY(m && m->riseTimeS);
    QCOMPARE(panel.metricsTable()->item(1, 2)->text(), QString::number(*m->riseTimeS, 'f', 3));
    QCOMPARE(panel.metricsTable()->item(1, 6)->text(), QString::number(m->iae, 'f', 1));
    // The stiffer gains rise faster than the thesis gains.
    const auto m0 = control::stepMetrics(panel.runs()[0].record);
    QVERIFY(m0);
    QVERIFY(!m0->riseTimeS || *m0->riseTimeS > *m->riseTimeS);
}

void TstPidPanel::exportCsvAndPng() {
    OfflinePidTuning backend;
    PidPanel panel;
    panel.addBackend(&backend);
    panel.resize(1200, 800);
    panel.show();
    runStepWith(panel, {0.8, 2, 0.01});
    runStepWith(panel, {1.5, 5, 0.02});
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString csv = dir.filePath("runs.csv");
    QCOMPARE(panel.exportCsv(csv), QString());
    QFile f(csv);
    QVERIFY(f.open(QIODevice::ReadOnly | QIODevice::Text));
    const QStringList lines = QString::fromUtf8(f.readAll()).split('\n', Qt::SkipEmptyParts);
    QCOMPARE(lines.first(),
             QStringLiteral("run,column,kp,ki,kd,time_s,setpoint_counts,position_counts,error_counts,output_pwm"));
    const std::size_t samples = panel.runs()[0].record.size() + panel.runs()[1].record.size();
    QCOMPARE(std::size_t(lines.size() - 1), samples);
    const QStringList last = lines.last().split(',');
    QCOMPARE(last.size(), 10);
    QCOMPARE(last[0], QStringLiteral("2"));
    QCOMPARE(last[1], QStringLiteral("A"));
    QCOMPARE(last[2].toDouble(), 1.5);
    QCOMPARE(last[7].toDouble(), panel.runs()[1].record.position.back());
    // A directory that does not exist: a clear error, no file.
    const QString bad = dir.filePath("missing/runs.csv");
    QVERIFY(panel.exportCsv(bad).startsWith(QStringLiteral("Cannot write ") + bad));

    const QString png = dir.filePath("plots.png");
    QCOMPARE(panel.exportPng(png), QString());
    QImage img(png);
    QVERIFY(!img.isNull());
    QVERIFY(img.width() > 300 && img.height() > 300);
}

void TstPidPanel::autotuneSuggestsAndApplies() {
    OfflinePidTuning backend;
    backend.setReplaySpeed(8.0); // the live plot grows eight times faster than real time
    PidPanel panel;
    panel.addBackend(&backend);
    panel.show();
    panel.setColumn(0);
    QSignalSpy live(&backend, &delta::device::PidTuning::autotuneSamples);
    QSignalSpy done(&panel, &PidPanel::autotuneDone);
    QSignalSpy failed(&backend, &delta::device::PidTuning::failed);
    QTest::mouseClick(panel.autotuneButton(), Qt::LeftButton);
    QVERIFY2(done.count() == 1 || done.wait(30000),
             failed.isEmpty() ? "no result, no failure" : qPrintable(failed.last().at(0).toString()));
    QVERIFY(live.count() >= 3); // the oscillation arrived in several pieces
    QVERIFY(panel.autotuneSampleCount() > 1000);
    QVERIFY(panel.lastAutotune());
    const control::RelayAnalysis a = *panel.lastAutotune();
    QVERIFY(a.ku > 0 && a.tuS > 0 && a.cycles >= 2);
    QCOMPARE(panel.suggestionTable()->rowCount(), 4);
    QCOMPARE(panel.suggestions().size(), std::size_t(4));
    const control::PidGains zn = control::tune(control::TuningRule::ZieglerNichols, a.ku, a.tuS);
    QCOMPARE(panel.suggestions()[0].gains, zn);
    // One click applies the suggestion to the boxes and the backend.
    QSignalSpy reported(&backend, &delta::device::PidTuning::gainsReported);
    auto* apply = qobject_cast<QPushButton*>(panel.suggestionTable()->cellWidget(3, 4));
    QVERIFY(apply);
    QTest::mouseClick(apply, Qt::LeftButton);
    const control::PidGains none = control::tune(control::TuningRule::NoOvershoot, a.ku, a.tuS);
    QVERIFY(std::abs(panel.editedGains().kp - none.kp) < 1e-5);
    QVERIFY(std::abs(panel.editedGains().kd - none.kd) < 1e-5);
    QVERIFY(reported.count() >= 1);
    const auto g = qvariant_cast<control::PidGains>(reported.last().at(1));
    QVERIFY(std::abs(g.kp - none.kp) < 1e-5);
}

void TstPidPanel::runsArePerColumn() {
    OfflinePidTuning backend;
    PidPanel panel;
    panel.addBackend(&backend);
    panel.setColumn(0);
    runStepWith(panel, {0.8, 2, 0.01});
    panel.setColumn(2);
    QCOMPARE(panel.metricsTable()->rowCount(), 0);
    QCOMPARE(panel.responseChart()->series().size(), 0);
    runStepWith(panel, {0.9, 2, 0.01});
    QCOMPARE(panel.metricsTable()->rowCount(), 1);
    panel.setColumn(0);
    QCOMPARE(panel.metricsTable()->rowCount(), 1);
    QCOMPARE(panel.runsOfColumn(0).size(), std::size_t(1));
    QCOMPARE(panel.runsOfColumn(2).front()->column, 2);
    panel.clearRuns();
    QCOMPARE(panel.runsOfColumn(0).size(), std::size_t(0));
    QCOMPARE(panel.runsOfColumn(2).size(), std::size_t(1));
}

QTEST_MAIN(TstPidPanel)
#include "tst_pid_panel.moc"
