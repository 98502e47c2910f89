// The window's offer of the connected robot's own geometry: a session on the thesis profile connected to the scripted
// fake Marlin (tests/support/scripted_firmware.h, the transcript's replies) on a real pty shows the non-modal bar with
// what the robot reported; "Use it" makes the session check against the robot's profile and saves it; our own
// firmware (no geometry of its own) gets no bar.
#include "scripted_firmware.h"
#include "sim_session.h"

#include "device/robot_geometry.h"
#include "device/robot_session.h"
#include "ui/studio/robot_profile_offer.h"

#include <QMainWindow>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

using namespace delta;
using namespace delta::device;
using namespace delta::ui;

class TstRobotProfileOffer : public QObject {
    Q_OBJECT
private slots:
    void offersAndUsesTheMarlinGeometry() {
        QTemporaryDir dir;
        MarlinTranscript t;
        QString error;
        QVERIFY2(MarlinTranscript::load(MarlinTranscript::defaultPath(), t, &error), qPrintable(error));
        ScriptedFirmware fw(t, ScriptedFirmware::Options{});
        QVERIFY2(fw.start(dir.filePath(QStringLiteral("marlin")), &error), qPrintable(error));
        QMainWindow window;
        RobotSession s(RobotProfile::thesisPrototype());
        const QString path = dir.filePath(QStringLiteral("robot-profile.json"));
        RobotProfileOffer offer(&s, &window, path);
        QVERIFY(!offer.offered());
        QVERIFY(connectSession(s, fw.linkPath(), 10000));
        QTRY_VERIFY_WITH_TIMEOUT(offer.offered(), 5000);
        QVERIFY2(offer.text().contains(QStringLiteral("differs from the loaded profile \"Thesis prototype")),
                 qPrintable(offer.text()));
        QVERIFY2(offer.text().contains(QStringLiteral("rods 230 mm, radius 124 mm, height 250 mm")),
                 qPrintable(offer.text()));
        QVERIFY(s.kinematics().check({0, 0, 300}).ok()); // the thesis profile, until "Use it"
        QSignalSpy used(&offer, &RobotProfileOffer::used);
        offer.use();
        QCOMPARE(used.size(), 1);
        QVERIFY(!offer.offered());
        QCOMPARE(s.kinematics().check({0, 0, 300}).reach, Reach::RunnerAboveTravel);
        const ProfileLoad saved = loadProfileFile(path.toStdString());
        QVERIFY(saved.profile);
        QVERIFY(!geometryDiffers(*saved.profile, s.profile()));
    }
};

QTEST_MAIN(TstRobotProfileOffer)
#include "tst_robot_profile_offer.moc"
