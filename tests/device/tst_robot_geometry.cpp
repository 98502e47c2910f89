// Tests of the connected robot's geometry at the device level: a Marlin delta's M503 lines (the transcript's,
// ../shared/reference/marlin-2.1-delta-replies.txt) to a profile with its summary, our firmware and a reply without
// geometry refused with the reason, and a session checking moves against the robot's profile once it is set.
#include "device/robot_geometry.h"
#include "device/robot_session.h"
#include "device/sim_transport.h"

#include <QSignalSpy>
#include <QTest>

using namespace delta;
using namespace delta::device;

namespace {

const QString kMarlinName = QStringLiteral("Marlin bugfix-2.1.x (Dec 18 2026 07:48:24)");

// The geometry part of the transcript's M503 reply, as Marlin sent it.
const QStringList kM503 = {
    QStringLiteral("echo:; Steps per unit:"),
    QStringLiteral("echo:  M92 X80.00 Y80.00 Z80.00"),
    QStringLiteral("echo:; Delta (L<diagonal-rod> R<radius> H<height> S<seg-per-sec> XYZ<tower-angle-trim> "
                   "ABC<rod-trim>):"),
    QStringLiteral("echo:  M665 L230.00 R124.00 H250.00 S200.00 X0.00 Y0.00 Z0.00 A0.00 B0.00 C0.00"),
    QStringLiteral("echo:; Endstop adjustment:"),
    QStringLiteral("echo:  M666 X0.00 Y0.00 Z0.00"),
};

} // namespace

class TstRobotGeometry : public QObject {
    Q_OBJECT
private slots:
    void marlinReportToProfile() {
        const RobotGeometry g = robotGeometryFromReport(kMarlinName, kM503);
        QVERIFY2(g.profile, qPrintable(g.why));
        QVERIFY(g.why.isEmpty());
        QCOMPARE(g.summary(), QStringLiteral("Marlin delta: rods 230 mm, radius 124 mm, height 250 mm, towers at 210°, "
                                             "330°, 90°, printable radius 90.8 mm (assumed: Marlin does not report "
                                             "it)"));
        QVERIFY(geometryDiffers(*g.profile, RobotProfile::thesisPrototype()));
        RobotProfile renamed = *g.profile;
        renamed.name = "saved under another name";
        QVERIFY(!geometryDiffers(*g.profile, renamed));
        // A printable radius the user knows replaces the assumption (and the reach built from it).
        const RobotGeometry given = robotGeometryFromReport(kMarlinName, kM503, MarlinAssumptions{80.0});
        QVERIFY(given.profile);
        QVERIFY(!given.printableRadiusAssumed);
        QVERIFY(given.summary().endsWith(QStringLiteral("printable radius 80 mm")));
        QVERIFY(geometryDiffers(*g.profile, *given.profile));
    }

    void noGeometryRefusedWithReason() {
        const RobotGeometry ours = robotGeometryFromReport(QStringLiteral("DeltaStudio 0.1.0 (board:host)"), kM503);
        QVERIFY(!ours.profile);
        QVERIFY2(ours.why.contains(QStringLiteral("reports no geometry of its own")), qPrintable(ours.why));
        QStringList noDelta = kM503;
        noDelta.removeAt(3); // the M665 line
        const RobotGeometry none = robotGeometryFromReport(kMarlinName, noDelta);
        QVERIFY(!none.profile);
        QVERIFY2(none.why.contains(QStringLiteral("M503: M665: not in the reply")), qPrintable(none.why));
        QStringList bad = kM503;
        bad[5] = QStringLiteral("echo:  M666 X0.00 Y0.00 Z1.00");
        const RobotGeometry wrong = robotGeometryFromReport(kMarlinName, bad);
        QVERIFY(!wrong.profile);
        QVERIFY2(wrong.why.contains(QStringLiteral("M503:6: M666 Z: must be ≤ 0")), qPrintable(wrong.why));
    }

#ifdef DELTA_HAVE_SIM_ROBOT
    void sessionChecksMovesAgainstTheRobotsProfile() {
        // The in-process robot is ours (thesis geometry); what is tested is the session's check before anything is
        // sent: once the Marlin robot's profile is set, Z 300 is refused with the reason (its H is 250), nothing sent.
        RobotSession s(RobotProfile::thesisPrototype());
        SimTransport::Options o;
        o.config.instantMotion = true;
        QSignalSpy up(&s, &RobotSession::connected);
        QVERIFY(s.connectTransport(std::make_unique<SimTransport>(o)));
        QVERIFY(up.wait(5000) || !up.isEmpty());
        QVERIFY(QTest::qWaitFor([&] { return s.protocol()->isIdle(); }, 5000));
        QVERIFY(s.home());
        QVERIFY(QTest::qWaitFor([&] { return s.settled() && s.homed() == Homed::Yes; }, 60000));
        // The thesis profile takes (0, 0, 300) (its home is at Z ~340) ...
        QVERIFY(s.kinematics().check({0, 0, 300}).ok());
        const RobotGeometry g = robotGeometryFromReport(kMarlinName, kM503);
        QVERIFY(g.profile);
        s.setProfile(*g.profile);
        QCOMPARE(s.profile(), *g.profile);
        const auto sent = s.protocol()->stats().linesSent;
        const Result r = s.moveTo(0, 0, 300, 20);
        QVERIFY(!r);
        QCOMPARE(r.kind(), Failure::OutsideWorkspace);
        QVERIFY2(r.message().contains(QStringLiteral("(0, 0, 300) is outside the workspace")), qPrintable(r.message()));
        QVERIFY2(r.message().contains(QStringLiteral("50 mm above its top limit")), qPrintable(r.message()));
        QCOMPARE(s.protocol()->stats().linesSent, sent);
        // ... and the Marlin robot reaches (0, −80, 100), which the thesis profile refuses.
        QVERIFY(s.kinematics().check({0, -80, 100}).ok());
        QVERIFY(!Kinematics(RobotProfile::thesisPrototype()).check({0, -80, 100}).ok());
    }
#endif
};

QTEST_MAIN(TstRobotGeometry)
#include "tst_robot_geometry.moc"
