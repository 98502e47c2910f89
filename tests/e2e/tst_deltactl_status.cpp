// deltactl against deltasim on a real pty: status says only what the robot reported (position unknown before homing, a
// standing alarm as the state), clear-alarm clears it.
#include "deltactl_process.h"
#include "deltasim_process.h"

#include <QFile>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QProcess>
#include <QTest>

namespace {
using Run = DeltactlRun;

QJsonObject statusJson(const QString& port, QByteArray* raw) {
    const Run r = runDeltactl({QStringLiteral("status"), QStringLiteral("--port"), port, QStringLiteral("--json")});
    *raw = r.out + r.err;
    if (r.exitCode != 0)
        return {};
    return QJsonDocument::fromJson(r.out).object();
}
} // namespace

class TstDeltactlStatus : public QObject {
    Q_OBJECT
private slots:
    void statusShowsOnlyWhatTheRobotReported() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--fast"), QStringLiteral("--instant")}, &error), qPrintable(error));
        const QString port = sim.linkPath();
        QByteArray raw;

        // Not homed: no position is invented; the counts are the robot's.
        QJsonObject s = statusJson(port, &raw);
        QVERIFY2(!s.isEmpty(), raw.constData());
        QCOMPARE(s["state"].toString(), QStringLiteral("idle"));
        QCOMPARE(s["homed"], QJsonValue(false));
        const QJsonObject pos = s["position"].toObject();
        QCOMPARE(pos["known"], QJsonValue(false));
        QVERIFY2(pos["xMm"].isNull() && pos["zMm"].isNull(), raw.constData());
        QCOMPARE(pos["counts"].toArray().size(), 3);
        QVERIFY(s["switches"].isArray());
        const Run text = runDeltactl({QStringLiteral("status"), QStringLiteral("--port"), port});
        QCOMPARE(text.exitCode, 0);
        QVERIFY2(text.out.contains("state: idle (not homed)") &&
                     text.out.contains("position unknown (not homed), counts A "),
                 text.out.constData());

        // An emergency stop raised outside any deltactl session: the next one shows the alarm.
        {
            QFile pty(port);
            QVERIFY(pty.open(QIODevice::ReadWrite | QIODevice::Unbuffered));
            QVERIFY(pty.write("M112\n") == 5);
            pty.close();
        }
        QTest::qWait(200); // deltasim reads the pty at its own pace
        s = statusJson(port, &raw);
        QVERIFY2(!s.isEmpty(), raw.constData());
        QCOMPARE(s["state"].toString(), QStringLiteral("alarm"));
        QCOMPARE(s["alarm"].toObject()["code"].toString(), QStringLiteral("ESTOP"));
        QCOMPARE(s["position"].toObject()["known"], QJsonValue(false));
        const Run alarmText = runDeltactl({QStringLiteral("status"), QStringLiteral("--port"), port});
        QVERIFY2(alarmText.out.contains("state: alarm (ESTOP: emergency stop (M112)"), alarmText.out.constData());
        // Homing is refused while it stands, with the firmware's reason.
        const Run home = runDeltactl({QStringLiteral("home"), QStringLiteral("--port"), port});
        QCOMPARE(home.exitCode, 5);

        const Run clear = runDeltactl({QStringLiteral("clear-alarm"), QStringLiteral("--port"), port});
        QVERIFY2(clear.exitCode == 0 && clear.out.contains("alarm ESTOP cleared"), (clear.out + clear.err).constData());
        s = statusJson(port, &raw);
        QCOMPARE(s["state"].toString(), QStringLiteral("idle"));
        QVERIFY(s["alarm"].isNull());

        // Homed: now the position is the robot's.
        const Run homed = runDeltactl({QStringLiteral("home"), QStringLiteral("--port"), port});
        QVERIFY2(homed.exitCode == 0, (homed.out + homed.err).constData());
        s = statusJson(port, &raw);
        QCOMPARE(s["homed"], QJsonValue(true));
        QCOMPARE(s["position"].toObject()["known"], QJsonValue(true));
        QVERIFY(s["position"].toObject()["zMm"].toDouble() > 100);
    }
};

QTEST_GUILESS_MAIN(TstDeltactlStatus)
#include "tst_deltactl_status.moc"
