// The G-code panel's Run on the in-process simulated robot: a robot that is not homed is homed first once the user
// says so (the question names why; Cancel sends nothing; a job the check refuses asks nothing), then the job runs
// from the position the robot reported. What the robot did comes from the simulated firmware's executed lines and
// the plant's true effector.
#include "core/program/program_validation.h"
#include "device/job_streamer.h"
#include "device/robot_session.h"
#include "device/sim_transport.h"
#include "firmware/sim/simulated_robot.h"
#include "ui/common/message_label.h"
#include "ui/gcode/gcode_panel.h"

#include <QAbstractButton>
#include <QAction>
#include <QLabel>
#include <QMessageBox>
#include <QSignalSpy>
#include <QTest>

#include <cmath>

using namespace delta;
using State = device::RobotState;

class TstGcodeRun : public QObject {
    Q_OBJECT

    std::unique_ptr<device::RobotSession> session_;
    std::unique_ptr<device::JobStreamer> streamer_;
    std::unique_ptr<ui::GcodePanel> panel_;
    device::SimTransport* sim_ = nullptr;
    QStringList executed_;
    const double homeZ_ = homePositionMm(RobotProfile::thesisPrototype()).z();

    QMessageBox* question() const { return panel_->findChild<QMessageBox*>(QStringLiteral("homeFirstQuestion")); }
    QString summary() const { return panel_->findChild<ui::MessageLabel*>(QStringLiteral("jobSummary"))->message(); }
    QStringList motion() const {
        QStringList m;
        for (const QString& l : executed_)
            if (l.startsWith(QLatin1Char('G')))
                m << l;
        return m;
    }

private slots:
    void initTestCase() {
        session_ = std::make_unique<device::RobotSession>(RobotProfile::thesisPrototype());
        device::SimTransport::Options options;
        options.speed = 8;
        auto transport = std::make_unique<device::SimTransport>(options);
        sim_ = transport.get();
        QVERIFY(session_->connectTransport(std::move(transport)).ok());
        QVERIFY(QTest::qWaitFor([this] { return session_->settled(); }, 20000));
        QVERIFY(sim_->robot());
        sim_->robot()->setExecutedLineHandler([this](const std::string& l) { executed_ << QString::fromStdString(l); });
        streamer_ = std::make_unique<device::JobStreamer>(session_.get());
        panel_ =
            std::make_unique<ui::GcodePanel>(session_.get(), streamer_.get(), nullptr, RobotProfile::thesisPrototype());
        panel_->show();
        QCOMPARE(session_->homed(), device::Homed::No);
    }

    // A job the check refuses is not a reason to home the robot: no question, nothing sent.
    void aRefusedJobAsksNothing() {
        panel_->setText(QStringLiteral("G90\nG1 X400 Y0 Z100 F600\n"));
        const quint64 sent = session_->protocol()->stats().linesSent;
        QVERIFY(!panel_->runJob());
        QTest::qWait(100);
        QVERIFY(!question());
        QCOMPARE(session_->protocol()->stats().linesSent, sent);
        QCOMPARE(session_->homed(), device::Homed::No);
    }

    void cancelSendsNothing() {
        panel_->setText(QStringLiteral("G90\nG1 X5 Y0 Z%1 F3000\n").arg(std::round(homeZ_) - 20));
        // Validate says where the check started: not from a made-up position.
        QVERIFY(panel_->validateProgram());
        QVERIFY2(summary().contains(QLatin1String("start position unknown (the robot is not homed): checked from the "
                                                  "home position")),
                 qPrintable(summary()));
        const quint64 sent = session_->protocol()->stats().linesSent;
        QVERIFY(panel_->runJob());
        QTRY_VERIFY(question() && question()->isVisible());
        QVERIFY2(question()->text().contains(QLatin1String("the robot is not homed")), qPrintable(question()->text()));
        QAbstractButton* cancel = question()->button(QMessageBox::Cancel);
        QVERIFY(cancel);
        cancel->click();
        QTRY_VERIFY(!question());
        QVERIFY2(summary().contains(QLatin1String("Not run: the robot is not homed (nothing sent)")),
                 qPrintable(summary()));
        QTest::qWait(200);
        QCOMPARE(session_->protocol()->stats().linesSent, sent);
        QVERIFY(motion().isEmpty());
        QCOMPARE(streamer_->state(), device::JobStreamer::State::Idle);
    }

    void homeAndRunHomesThenRunsTheJob() {
        const double z = std::round(homeZ_) - 20;
        panel_->setText(QStringLiteral("G90\nG1 X5 Y0 Z%1 F3000\nG1 X5 Y5 Z%1\n").arg(z));
        QSignalSpy finished(streamer_.get(), &device::JobStreamer::finished);
        QVERIFY(panel_->runJob());
        QTRY_VERIFY(question() && question()->isVisible());
        auto* yes = question()->findChild<QAbstractButton*>(QStringLiteral("homeAndRun"));
        QVERIFY(yes);
        yes->click();
        QTRY_VERIFY_WITH_TIMEOUT(
            summary().contains(QLatin1String("Homing before the job")) || session_->state() == State::Homing, 5000);
        QVERIFY(!panel_->runAction()->isEnabled()); // no second run while it homes
        QVERIFY2(finished.wait(120000) || finished.count() == 1, qPrintable(summary()));
        QCOMPARE(session_->homed(), device::Homed::Yes);
        QCOMPARE(motion(),
                 QStringList({QStringLiteral("G28"), QStringLiteral("G90"), QStringLiteral("G1 X5 Y0 Z%1 F3000").arg(z),
                              QStringLiteral("G1 X5 Y5 Z%1").arg(z)}));
        // The check started where the robot reported itself after the homing.
        QVERIFY2(streamer_->lastCheck().startNote.isEmpty(), qPrintable(streamer_->lastCheck().startNote));
        // The plant's true effector is at the last point.
        QTRY_VERIFY_WITH_TIMEOUT(
            [&] {
                const auto e = sim_->robot()->effectorMm();
                return std::hypot(e.x - 5, e.y - 5) < 0.2 && std::abs(e.z - z) < 0.2;
            }(),
            10000);
    }

    // From where the robot stands (jogged there): its reported Z becomes the file's Z 0; a job drawing at Z 0 runs
    // at that height, and the panel shows the mapping and the paper height in effect.
    void paperHeightFromTheRobotsPosition() {
        const double paperZ = session_->position().zMm;
        panel_->paperHeightAction()->trigger();
        QVERIFY(streamer_->model().cam.paperZMm.has_value());
        QCOMPARE(*streamer_->model().cam.paperZMm, paperZ);
        auto* options = panel_->findChild<QLabel*>(QStringLiteral("jobOptions"));
        QVERIFY(options);
        QVERIFY2(options->text().contains(QStringLiteral("paper height Z %1 mm").arg(paperZ, 0, 'f', 2)) &&
                     options->text().startsWith(QLatin1String("Pen: ")),
                 qPrintable(options->text()));
        const int before = int(motion().size());
        panel_->setText(QStringLiteral("G90\nG1 X0 Y0 Z0 F3000\nM8\n"));
        QSignalSpy finished(streamer_.get(), &device::JobStreamer::finished);
        QVERIFY(panel_->runJob());
        QVERIFY(finished.wait(60000) || finished.count() == 1);
        QVERIFY2(options->text().contains(QLatin1String("ignored")), qPrintable(options->text()));
        const QStringList ran = motion().mid(before);
        QVERIFY2(!ran.isEmpty() && ran.last().startsWith(QLatin1String("G1 X0 Y0 Z")), qPrintable(ran.join('\n')));
        QTRY_VERIFY_WITH_TIMEOUT(
            [&] {
                const auto e = sim_->robot()->effectorMm();
                return std::hypot(e.x, e.y) < 0.2 && std::abs(e.z - paperZ) < 0.2;
            }(),
            10000);
    }

    void cleanupTestCase() {
        panel_.reset();
        streamer_.reset();
        session_.reset();
    }
};

QTEST_MAIN(TstGcodeRun)
#include "tst_gcode_run.moc"
