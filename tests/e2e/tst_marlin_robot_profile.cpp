// The connected Marlin delta's own geometry, end to end: the scripted fake Marlin (tests/support/scripted_firmware.h,
// the transcript's replies) on a real pty, deltactl run as a user would (`robot-profile`, `move --profile robot`) and
// a RobotSession on the profile read from the fake's M503: what the robot reaches is taken, what it does not is
// refused with the reason and never sent.
#include "deltactl_process.h"
#include "scripted_firmware.h"
#include "sim_session.h"

#include "device/robot_geometry.h"
#include "device/robot_session.h"

#include <QFile>
#include <QJsonDocument>
#include <QJsonObject>
#include <QTemporaryDir>
#include <QtTest>

using namespace delta;
using namespace delta::device;

class TstMarlinRobotProfile : public QObject {
    Q_OBJECT
    MarlinTranscript transcript_;
    QTemporaryDir dir_;

    bool startFake(std::unique_ptr<ScriptedFirmware>& fw, const QString& name) {
        fw = std::make_unique<ScriptedFirmware>(transcript_, ScriptedFirmware::Options{});
        QString error;
        if (!fw->start(dir_.filePath(name), &error)) {
            qWarning("%s", qPrintable(error));
            return false;
        }
        return true;
    }
    // deltactl against the fake; the exit code, and everything it wrote in *output.
    int deltactl(const QStringList& args, ScriptedFirmware& fw, QString* output) {
        DeltactlProcess p(dir_.filePath(QStringLiteral("state")));
        const DeltactlProcess::Outcome o =
            p.runPumping(args + QStringList{QStringLiteral("--port"), fw.linkPath(), QStringLiteral("--baud"),
                                            QStringLiteral("250000")},
                         60000);
        *output = o.output;
        return o.ended ? p.process.exitCode() : -1;
    }
    static bool tookMove(const ScriptedFirmware& fw) {
        for (const QString& c : fw.commands())
            if (c.startsWith(QLatin1String("G1")) || c.startsWith(QLatin1String("G0")))
                return true;
        return false;
    }

private slots:
    void initTestCase() {
        QString error;
        QVERIFY2(MarlinTranscript::load(MarlinTranscript::defaultPath(), transcript_, &error), qPrintable(error));
        QVERIFY(dir_.isValid());
    }

    void robotProfileShowsTheReportedGeometry() {
        std::unique_ptr<ScriptedFirmware> fw;
        QVERIFY(startFake(fw, QStringLiteral("m1")));
        QString output;
        const QString saved = dir_.filePath(QStringLiteral("marlin.json"));
        const int code = deltactl(
            {QStringLiteral("robot-profile"), QStringLiteral("--json"), QStringLiteral("--save"), saved}, *fw, &output);
        QVERIFY2(code == 0, qPrintable(output));
        const QJsonObject j = QJsonDocument::fromJson(output.toUtf8()).object();
        const QJsonObject g = j["geometry"].toObject();
        QCOMPARE(g["rodMm"].toDouble(), 230.0);
        QCOMPARE(g["radiusMm"].toDouble(), 124.0);
        QCOMPARE(g["heightMm"].toDouble(), 250.0);
        QCOMPARE(g["printableRadiusAssumed"].toBool(), true);
        // The saved file is a profile like any other, and it is the one built from the transcript's lines.
        const ProfileLoad load = loadProfileFile(saved.toStdString());
        QVERIFY(load.profile);
        QStringList m503;
        for (const auto& e : transcript_.exchanges)
            if (e.sent == QLatin1String("M503"))
                m503 = e.replies;
        const RobotGeometry fromTranscript = robotGeometryFromReport(QStringLiteral("Marlin"), m503);
        QVERIFY(fromTranscript.profile);
        QVERIFY(!geometryDiffers(*load.profile, *fromTranscript.profile));
        QVERIFY(!tookMove(*fw));
    }

    void movesCheckedAgainstTheRobot() {
        std::unique_ptr<ScriptedFirmware> fw;
        QVERIFY(startFake(fw, QStringLiteral("m2")));
        QString output;
        // Issue 17 item 5: Z 300 is above the robot's H 250: refused with the reason (exit 3), nothing sent.
        int code = deltactl({QStringLiteral("move"), QStringLiteral("0"), QStringLiteral("0"), QStringLiteral("300"),
                             QStringLiteral("--profile"), QStringLiteral("robot")},
                            *fw, &output);
        QVERIFY2(code == 3, qPrintable(output));
        QVERIFY2(output.contains(QStringLiteral("(0, 0, 300) is outside the workspace")), qPrintable(output));
        QVERIFY2(output.contains(QStringLiteral("50 mm above its top limit")), qPrintable(output));
        QVERIFY2(output.contains(QStringLiteral("using the robot's own geometry: Marlin delta: rods 230 mm")),
                 qPrintable(output));
        // (0, −80, 100) is inside the robot's workspace: what stops it now is only that this deltactl has not homed
        // the Marlin (exit 5), where the thesis profile refuses the point itself (exit 3).
        code = deltactl({QStringLiteral("move"), QStringLiteral("0"), QStringLiteral("-80"), QStringLiteral("100"),
                         QStringLiteral("--profile"), QStringLiteral("robot")},
                        *fw, &output);
        QVERIFY2(code == 5 && output.contains(QStringLiteral("not homed")), qPrintable(output));
        code = deltactl({QStringLiteral("move"), QStringLiteral("0"), QStringLiteral("-80"), QStringLiteral("100")},
                        *fw, &output);
        QVERIFY2(code == 3 && output.contains(QStringLiteral("outside the workspace")), qPrintable(output));
        QVERIFY2(!tookMove(*fw), qPrintable(fw->commands().join('\n')));
    }

    void jobsCheckedAgainstTheRobot() {
        std::unique_ptr<ScriptedFirmware> fw;
        QVERIFY(startFake(fw, QStringLiteral("m4")));
        // A job whose second move goes above the robot's H 250: refused by the check before anything is streamed.
        const QString job = dir_.filePath(QStringLiteral("above.gcode"));
        QFile f(job);
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("G90\nG1 X0 Y-80 Z100 F3000\nG1 X0 Y0 Z300 F3000\n");
        f.close();
        QString output;
        const int code =
            deltactl({QStringLiteral("run"), job, QStringLiteral("--profile"), QStringLiteral("robot")}, *fw, &output);
        QVERIFY2(code == 3, qPrintable(output));
        QVERIFY2(output.contains(QStringLiteral("above its top limit")), qPrintable(output));
        QVERIFY2(!tookMove(*fw), qPrintable(fw->commands().join('\n')));
    }

    void sessionOnTheRobotsProfileMovesThere() {
        std::unique_ptr<ScriptedFirmware> fw;
        QVERIFY(startFake(fw, QStringLiteral("m3")));
        RobotSession s(RobotProfile::thesisPrototype());
        QVERIFY(connectSession(s, fw->linkPath(), 10000));
        QTRY_VERIFY_WITH_TIMEOUT(s.settled() && s.settingsAtConnect().has_value(), 5000);
        const RobotGeometry g = robotGeometryFromReport(s.firmware().firmwareName, *s.settingsAtConnect());
        QVERIFY2(g.profile, qPrintable(g.why));
        QVERIFY(geometryDiffers(*g.profile, s.profile()));
        s.setProfile(*g.profile);
        QString error;
        QVERIFY2(homeAndSettle(s, &error, 20000), qPrintable(error));
        QVERIFY(!s.moveTo(0, -200, 100, 20)); // the transcript's G1 X0 Y-200: Marlin clamps it; we refuse it
        QVERIFY(!tookMove(*fw));
        const Result r = s.moveTo(0, -80, 100, 20);
        QVERIFY2(r, qPrintable(r.message()));
        QTRY_VERIFY_WITH_TIMEOUT(s.settled(), 10000);
        QVERIFY2(fw->commands().contains(QStringLiteral("G1 X0 Y-80 Z100 F1200")),
                 qPrintable(fw->commands().join('\n')));
    }
};

QTEST_MAIN(TstMarlinRobotProfile)
#include "tst_marlin_robot_profile.moc"
