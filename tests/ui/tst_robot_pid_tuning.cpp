// RobotPidTuning against the in-process simulated robot: refusals, gains round trip (M301), a step on column A (M1101)
// with sane metrics, relay autotune (M303), two step runs through the panel.
#include "device/pid_tuning.h"
#include "device/robot_pid_tuning.h"
#include "ui/pid/pid_panel.h"

#include "device/robot_session.h"
#include "device/sim_transport.h"

#include <QtTest>

#include <QChart>
#include <QLegendMarker>
#include <QPushButton>
#include <QSignalSpy>
#include <QTableWidget>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>

using namespace delta;
using delta::device::PidTuning;
using delta::device::RobotPidTuning;
using delta::ui::PidPanel;
using State = delta::device::RobotState;

Q_DECLARE_METATYPE(std::vector<double>)

class TstRobotPidTuning : public QObject {
    Q_OBJECT
private:
    std::unique_ptr<device::RobotSession> session_;

    bool waitIdle(int timeoutMs = 60000) {
        return QTest::qWaitFor([this] { return session_->settled(); }, timeoutMs);
    }
    // The gains the firmware reports for `column` after a fresh M301 C<column>.
    std::optional<control::PidGains> firmwareGains(PidTuning& backend, int column) {
        QSignalSpy spy(&backend, &PidTuning::gainsReported);
        backend.requestGains(column);
        if (!QTest::qWaitFor([&] { return spy.count() > 0 && spy.last().at(0).toInt() == column; }, 10000))
            return std::nullopt;
        return qvariant_cast<control::PidGains>(spy.last().at(1));
    }
    // Homed and parked at (0, 0, 150), as refusalsAreFailures leaves the robot: each test that
    // moves needs it, and may run alone (`tst_robot_pid_tuning stepOnColumnAHasSaneMetrics`);
    // homes and parks when not homed yet.
    bool homedAndParked() {
        if (session_->homed() == device::Homed::Yes)
            return waitIdle();
        return waitIdle() && session_->home().ok() &&
               QTest::qWaitFor([this] { return session_->homed() == device::Homed::Yes; }, 120000) && waitIdle() &&
               session_->moveTo(0, 0, 150, 40).ok() && waitIdle();
    }
    static bool near(const control::PidGains& a, const control::PidGains& b) {
        return std::abs(a.kp - b.kp) < 1e-4 && std::abs(a.ki - b.ki) < 1e-4 && std::abs(a.kd - b.kd) < 1e-4;
    }

private slots:
    void initTestCase() {
        qRegisterMetaType<std::vector<double>>();
        session_ = std::make_unique<device::RobotSession>(RobotProfile::thesisPrototype());
        device::SimTransport::Options options;
        options.speed = 4; // simulated seconds per second: the suite stays short
        QVERIFY(session_->connectTransport(std::make_unique<device::SimTransport>(options)).ok());
        QVERIFY(QTest::qWaitFor([this] { return session_->state() == State::Idle; }, 20000));
    }

    void refusalsAreFailures() {
        // Not connected: the session's reason, nothing else.
        device::RobotSession offline(RobotProfile::thesisPrototype());
        RobotPidTuning away(&offline);
        QSignalSpy awayFailed(&away, &PidTuning::failed);
        QSignalSpy awaySteps(&away, &PidTuning::stepFinished);
        away.requestGains(0);
        away.runStep(0, 600, 1.0);
        away.runAutotune(0, {});
        away.saveGains();
        QCOMPARE(awayFailed.count(), 4);
        for (const auto& args : awayFailed)
            QVERIFY2(args.at(0).toString().contains(QStringLiteral("not connected")),
                     qPrintable(args.at(0).toString()));
        QCOMPARE(awaySteps.count(), 0);

        // Connected but not homed: the firmware's refusal, as failed(reason).
        QVERIFY(session_->homed() != device::Homed::Yes);
        RobotPidTuning backend(session_.get());
        QSignalSpy failed(&backend, &PidTuning::failed);
        QSignalSpy steps(&backend, &PidTuning::stepFinished);
        backend.runStep(0, 600, 1.0);
        QVERIFY(failed.count() == 1 || failed.wait(20000));
        QVERIFY2(failed.first().at(0).toString().contains(QStringLiteral("homed")),
                 qPrintable(failed.first().at(0).toString()));
        QVERIFY(!backend.busy());
        QVERIFY(waitIdle());
        // The session now knows: the next refusal comes before anything is sent.
        QCOMPARE(session_->homed(), device::Homed::No);
        backend.runAutotune(0, {});
        QCOMPARE(failed.count(), 2);
        QVERIFY(failed.last().at(0).toString().contains(QStringLiteral("not homed")));
        // A column that does not exist.
        backend.requestGains(5);
        QCOMPARE(failed.count(), 3);
        QVERIFY(failed.last().at(0).toString().contains(QStringLiteral("column 5")));
        QCOMPARE(steps.count(), 0);

        QVERIFY(homedAndParked()); // for the tests after this one
    }

    void applyThenRequestRoundTrips() {
        RobotPidTuning backend(session_.get());
        QSignalSpy failed(&backend, &PidTuning::failed);
        // The friction compensation F as the firmware holds it now.
        double frictionBefore = -1;
        {
            QSignalSpy raw(session_.get(), &device::RobotSession::gainsReported);
            QVERIFY(session_->requestGains(0).ok());
            QVERIFY(raw.wait(10000));
            frictionBefore = qvariant_cast<device::ColumnGains>(raw.last().at(0)).frictionPwm;
        }
        const control::PidGains wanted{9.5, 41.25, 0.1875};
        QSignalSpy reported(&backend, &PidTuning::gainsReported);
        backend.applyGains(0, wanted);
        QVERIFY(QTest::qWaitFor([&] { return reported.count() > 0; }, 10000));
        // The first report the panel sees is the firmware's answer after the set, not the old gains.
        QVERIFY(near(qvariant_cast<control::PidGains>(reported.first().at(1)), wanted));
        QVERIFY(waitIdle());

        // Another backend (a fresh panel) reads the same gains back from the firmware.
        RobotPidTuning other(session_.get());
        const auto back = firmwareGains(other, 0);
        QVERIFY(back);
        QVERIFY2(near(*back, wanted), qPrintable(QStringLiteral("%1 %2 %3").arg(back->kp).arg(back->ki).arg(back->kd)));
        // Columns B and C are untouched, and F of column A is kept.
        const auto b = firmwareGains(other, 1);
        QVERIFY(b && !near(*b, wanted));
        {
            QSignalSpy raw(session_.get(), &device::RobotSession::gainsReported);
            QVERIFY(session_->requestGains(0).ok());
            QVERIFY(raw.wait(10000));
            QCOMPARE(qvariant_cast<device::ColumnGains>(raw.last().at(0)).frictionPwm, frictionBefore);
        }
        QCOMPARE(failed.count(), 0);

        // Save: M500 goes out and the firmware confirms it (no failure).
        QSignalSpy messages(&backend, &PidTuning::message);
        backend.saveGains();
        QCOMPARE(messages.count(), 1);
        QVERIFY(waitIdle());
        QCOMPARE(failed.count(), 0);
        // Back to the firmware's defaults for the next tests.
        backend.applyGains(0, {12, 60, 0.3});
        QVERIFY(waitIdle());
    }

    void stepOnColumnAHasSaneMetrics() {
        QVERIFY(homedAndParked());
        RobotPidTuning backend(session_.get());
        QSignalSpy failed(&backend, &PidTuning::failed);
        QSignalSpy done(&backend, &PidTuning::stepFinished);
        // 600 counts (9.8 mm) take the saturated motor about 0.8 s (its no-load speed is near
        // 13 mm/s at 12 V): 3 s hold the rise and the settling.
        constexpr double kStep = 600, kDurationS = 3.0;
        backend.runStep(0, kStep, kDurationS);
        QVERIFY(backend.busy());
        // A second request while the first runs is refused, and says why.
        backend.runStep(1, kStep, kDurationS);
        QCOMPARE(failed.count(), 1);
        QVERIFY(failed.first().at(0).toString().contains(QStringLiteral("running")));
        QVERIFY2(done.wait(60000), failed.isEmpty() ? "" : qPrintable(failed.last().at(0).toString()));
        QCOMPARE(done.first().at(0).toInt(), 0);
        const auto record = qvariant_cast<control::StepRecord>(done.first().at(1));
        // 3 s at 1 kHz in at most 500 samples: every sixth tick.
        QCOMPARE(record.size(), std::size_t(500));
        QCOMPARE(record.output.size(), record.size());
        QVERIFY(std::abs(record.timeS[1] - record.timeS[0] - 0.006) < 1e-9);
        QVERIFY(record.timeS.back() > kDurationS - 0.01 && record.timeS.back() < kDurationS);
        // The set point is the step held (the first sample is the first tick acting on it).
        QCOMPARE(record.setPoint.front(), record.setPoint.back());
        QVERIFY(std::abs(record.setPoint.front() - kStep - record.position.front()) < 20);
        const auto m = control::stepMetrics(record);
        QVERIFY(m);
        qInfo("step %g counts on A, Kp 12 Ki 60 Kd 0.3: rise %.4f s, overshoot %.2f %%, settling %s s, ss error %.1f "
              "counts, "
              "IAE %.2f counts·s, final %.1f (from %.1f)",
              kStep, m->riseTimeS.value_or(-1), m->overshootPct,
              m->settlingTimeS ? qPrintable(QString::number(*m->settlingTimeS, 'f', 4)) : "none", m->steadyStateError,
              m->iae, m->finalValue, m->initialValue);
        QVERIFY(m->riseTimeS);
        QVERIFY(*m->riseTimeS > 0.1 && *m->riseTimeS < 1.5);
        QVERIFY(m->overshootPct >= 0 && m->overshootPct < 50);
        QVERIFY(m->settlingTimeS && *m->settlingTimeS < kDurationS);
        QVERIFY(std::abs(m->steadyStateError) < 0.05 * kStep);
        QVERIFY(std::abs(m->finalValue - m->initialValue - kStep) < 0.05 * kStep);
        // IAE: at least the area of the error while rising, at most the whole step for the record.
        QVERIFY(m->iae > 0.5 * kStep * *m->riseTimeS && m->iae < kStep * kDurationS);
        QCOMPARE(failed.count(), 1);
        QVERIFY(waitIdle());
    }

    void autotunePlotsRelaySamplesAndReportsKu() {
        QVERIFY(homedAndParked());
        RobotPidTuning backend(session_.get());
        QSignalSpy failed(&backend, &PidTuning::failed);
        QSignalSpy samples(&backend, &PidTuning::autotuneSamples);
        QSignalSpy done(&backend, &PidTuning::autotuneFinished);
        const int held = session_->position().counts[0];
        backend.runAutotune(0, {150, 5, 8});
        QVERIFY2(done.wait(120000), failed.isEmpty() ? "" : qPrintable(failed.last().at(0).toString()));
        QCOMPARE(failed.count(), 0);
        const auto a = qvariant_cast<control::RelayAnalysis>(done.first().at(1));
        qInfo("M303 on A (S150 H5 N8): Ku %.4f PWM/count, Tu %.4f s, amplitude %.1f counts; %lld live samples", a.ku,
              a.tuS, a.amplitude, static_cast<long long>(samples.count()));
        QVERIFY(a.ku > 0 && a.tuS > 0.01 && a.tuS < 5 && a.amplitude > 0);
        // Ku = 4h / (π a) (Åström–Hägglund), as the firmware computed it.
        // (the amplitude comes with one decimal)
        QVERIFY(std::abs(a.ku - 4 * 150 / (std::numbers::pi * a.amplitude)) < a.ku * (0.06 / a.amplitude + 0.005));
        QCOMPARE(a.cycles, 8);
        // Live samples: the firmware's relay samples of column A (M303 R20: every 20 ms by its tick
        // clock), in time order, covering the measured cycles, near where it rested (the relay swings
        // around the set point it held; the runner rests within the settling band of that set
        // point), and swinging about as far as the measured amplitude.
        QVERIFY(session_->firmware().autotuneSamples);
        double lastT = -1, minY = 1e300, maxY = -1e300;
        for (const auto& s : samples) {
            QCOMPARE(s.at(0).toInt(), 0);
            const auto t = qvariant_cast<std::vector<double>>(s.at(1));
            const auto y = qvariant_cast<std::vector<double>>(s.at(2));
            QCOMPARE(t.size(), std::size_t(1));
            QVERIFY(t[0] > lastT);
            if (lastT >= 0) // 20 ms apart; a sample dropped on a full output is rare
                QVERIFY2(t[0] - lastT < 0.0205 * 3, qPrintable(QString::number(t[0] - lastT)));
            lastT = t[0];
            minY = std::min(minY, y[0]);
            maxY = std::max(maxY, y[0]);
            QVERIFY2(std::abs(y[0] - held) < 4 * a.amplitude + 200, qPrintable(QString::number(y[0] - held)));
        }
        qInfo("samples span %.2f s, peak-to-peak %.0f counts", lastT, maxY - minY);
        QVERIFY(lastT >= 8 * a.tuS);
        QVERIFY(samples.count() >= 0.9 * lastT / 0.02);
        QVERIFY2(maxY - minY >= 1.5 * a.amplitude, qPrintable(QString::number(maxY - minY)));
        QVERIFY(waitIdle());
    }

    void twoStepRunsThroughThePanel() {
        QVERIFY(homedAndParked());
        device::OfflinePidTuning offline;
        RobotPidTuning robot(session_.get());
        PidPanel panel;
        panel.addBackend(&offline);
        panel.addBackend(&robot);
        panel.setCurrentBackend(1);
        QCOMPARE(panel.currentBackend(), &robot);
        panel.resize(1200, 800);
        panel.show();
        panel.setColumn(0);
        const control::PidGains stiff{12, 60, 0.3}, soft{0.8, 4, 0.01};
        for (const control::PidGains& g : {stiff, soft}) {
            QSignalSpy added(&panel, &PidPanel::runAdded);
            QVERIFY(waitIdle());
            panel.setEditedGains(g);
            QTest::mouseClick(panel.stepButton(), Qt::LeftButton);
            QVERIFY(added.wait(60000));
        }
        QCOMPARE(panel.runs().size(), std::size_t(2));
        QVERIFY(near(panel.runs()[0].gains, stiff));
        QVERIFY(near(panel.runs()[1].gains, soft));
        QCOMPARE(panel.metricsTable()->rowCount(), 2);
        QStringList legend;
        for (QLegendMarker* m : panel.responseChart()->legend()->markers())
            if (m->label() != QStringLiteral("set point"))
                legend << m->label();
        QCOMPARE(legend.size(), 2);
        QVERIFY(legend[0].contains(QStringLiteral("Kp 12 Ki 60 Kd 0.3")));
        QVERIFY(legend[1].contains(QStringLiteral("Kp 0.8 Ki 4 Kd 0.01")));
        // The softer gains leave the error longer (rise times are not comparable: the soft run
        // stalls short of the set point, so its 90 % mark comes sooner).
        const auto m0 = panel.runs()[0].metrics, m1 = panel.runs()[1].metrics;
        QVERIFY(m0 && m1 && m0->riseTimeS);
        qInfo("panel runs on A: stiff rise %.4f s IAE %.1f, soft rise %s s IAE %.1f ss error %.1f counts",
              *m0->riseTimeS, m0->iae, m1->riseTimeS ? qPrintable(QString::number(*m1->riseTimeS, 'f', 4)) : "none",
              m1->iae, m1->steadyStateError);
        QVERIFY(m1->iae > m0->iae);
        // The firmware holds the gains of the last run.
        QVERIFY(waitIdle());
        const auto held = firmwareGains(robot, 0);
        QVERIFY(held && near(*held, soft));
        robot.applyGains(0, stiff);
        QVERIFY(waitIdle());
    }
};

QTEST_MAIN(TstRobotPidTuning)
#include "tst_robot_pid_tuning.moc"
