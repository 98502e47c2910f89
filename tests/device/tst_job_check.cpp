// validateJob against the firmware's own rules (core/portable/command_rules.h): what the firmware would refuse is
// refused before sending.
#include "core/portable/command_rules.h"
#include "core/program/program_validation.h"
#include "device/job_streamer.h"
#include "device/sim_transport.h"

#include <QSignalSpy>

#include <QtTest>

using namespace delta;
using namespace delta::device;

namespace {

JobCheck check(const QByteArray& text) {
    auto source = JobSource::fromText(text, QStringLiteral("job.gcode"));
    const RobotProfile profile = RobotProfile::thesisPrototype();
    return validateJob(*source, profile, homePositionMm(profile));
}

const JobProblem* problemAt(const JobCheck& c, quint64 line) {
    for (const JobProblem& p : c.problems)
        if (p.line == line)
            return &p;
    return nullptr;
}

} // namespace

class TstJobCheck : public QObject {
    Q_OBJECT
private slots:
    void goodJobPasses() {
        const JobCheck c = check("G21\nG90\nG28\nG1 X0 Y0 Z250 F600\nG4 S3600\nG4 P0\nM280 P0 S90\nM400\nM114\n");
        QVERIFY2(c.ok(), qPrintable(c.text()));
        QCOMPARE(c.commands, quint64(9));
    }

    void firmwareRefusalsAreCaughtBeforeSending() {
        // Each of these passed the check and was refused by the firmware mid-job (after G28 and
        // the first moves had run): inches, an over-long dwell, another servo, a command the
        // firmware does not know, two commands on one line.
        const JobCheck c = check("G21\nG28\nG90\nG20\nG21\nG4 P99999999\nG4 S3601\nM280 P1 S90\n"
                                 "M30\nG90 G1 X1\nG1 X0 Y0 Z240 F600\n");
        QVERIFY(!c.ok());
        QVERIFY2(c.problemCount == 6, qPrintable(c.text()));
        struct Expected {
            quint64 line;
            const char* reason;
        };
        for (const Expected& e :
             {Expected{4, "G20 (inches): the firmware works in millimetres only (G21)"},
              Expected{6, "field P: G4: dwell must be 0..3600 s"}, Expected{7, "field S: G4: dwell must be 0..3600 s"},
              Expected{8, "field P: M280: only servo P0 (the gripper)"}, Expected{9, "the firmware does not know M30"},
              Expected{10, "field G: not a parameter of G90 in the firmware"}}) {
            const JobProblem* p = problemAt(c, e.line);
            QVERIFY2(p, qPrintable(QStringLiteral("line %1: %2").arg(e.line).arg(c.text())));
            QCOMPARE(p->reason, QString::fromLatin1(e.reason));
        }
        QCOMPARE(problemAt(c, 6)->toString(),
                 QStringLiteral("line 6: 'G4 P99999999': field P: G4: dwell must be 0..3600 s"));
        // The limit is the firmware's: 3600 s passes, a millisecond more does not.
        QVERIFY(check(QByteArray("G4 P") + QByteArray::number(qint64(portable::rules::kDwellMaxMs)) + "\n").ok());
        QVERIFY(!check(QByteArray("G4 P") + QByteArray::number(qint64(portable::rules::kDwellMaxMs) + 1) + "\n").ok());
    }

    void refusedJobSendsNothing() {
        // Against the in-process robot (the real firmware core): the streamer refuses the job
        // before its first byte; nothing runs. The same line sent alone is what the firmware refuses.
        RobotSession session(RobotProfile::thesisPrototype());
        SimTransport::Options o;
        o.config.instantMotion = true;
        QSignalSpy up(&session, &RobotSession::connected);
        QVERIFY(session.connectTransport(std::make_unique<SimTransport>(o)));
        QVERIFY(up.wait(5000) || !up.isEmpty());
        QVERIFY(QTest::qWaitFor([&] { return session.protocol()->isIdle(); }, 5000));
        auto* sim = qobject_cast<SimTransport*>(session.transport());
        QVERIFY(sim && sim->robot());
        QStringList executed;
        sim->robot()->setExecutedLineHandler([&](const std::string& l) { executed << QString::fromStdString(l); });
        const auto sentBefore = session.protocol()->stats().linesSent;
        JobStreamer streamer(&session);
        const Result r = streamer.runText("G28\nG4 P99999999\nG1 X0 Y0 Z250 F600\n", QStringLiteral("dwell.gcode"));
        QVERIFY(!r);
        QVERIFY2(r.message().contains(QLatin1String("line 2: 'G4 P99999999': field P: G4: dwell must be 0..3600 s")),
                 qPrintable(r.message()));
        QCOMPARE(session.protocol()->stats().linesSent, sentBefore);
        QTest::qWait(100);
        QVERIFY2(executed.isEmpty(), qPrintable(executed.join(QLatin1Char('|'))));
        QSignalSpy lines(&session, &RobotSession::consoleLine);
        QVERIFY(session.sendRaw(QStringLiteral("G4 P99999999")));
        QVERIFY(QTest::qWaitFor(
            [&] {
                for (const QList<QVariant>& l : lines)
                    for (const QVariant& v : l)
                        if (v.toString().contains(QLatin1String("Error:G4: dwell must be 0..3600 s")))
                            return true;
                return false;
            },
            5000));
    }
};

QTEST_GUILESS_MAIN(TstJobCheck)
#include "tst_job_check.moc"
