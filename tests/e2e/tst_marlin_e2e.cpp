// deltactl against a stock Marlin 2.x delta replayed from its transcript on a real pty
// (tests/support/scripted_firmware.h): status names the dialect and says only what the firmware backs (version 1.0, the
// switches, no position before our own homing), commands Marlin lacks are refused before anything is sent, homing reads
// the position, a 500-move job streams ahead on the oks' P/B.
#include "deltactl_process.h"
#include "scripted_firmware.h"

#include <QFile>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QTemporaryDir>
#include <QTest>

#include <cmath>

class TstMarlinE2e : public QObject {
    Q_OBJECT
    QTemporaryDir dir_;
    MarlinTranscript transcript_;
    std::unique_ptr<ScriptedFirmware> fw_;

    DeltactlProcess::Outcome deltactl(const QStringList& args, int* exitCode, int ms = 60000) {
        DeltactlProcess p(dir_.filePath(QStringLiteral("state")));
        DeltactlProcess::Outcome o = p.runPumping(args + QStringList{QStringLiteral("--port"), fw_->linkPath()}, ms);
        *exitCode = o.ended ? p.process.exitCode() : -1;
        return o;
    }
    QJsonObject status(QString* raw) {
        int code = -1;
        const DeltactlProcess::Outcome o = deltactl({QStringLiteral("status"), QStringLiteral("--json")}, &code);
        *raw = o.output;
        if (code != 0)
            return {};
        const int brace = o.output.indexOf(QLatin1Char('{'));
        return QJsonDocument::fromJson(o.output.mid(brace).toUtf8()).object();
    }

private slots:
    void initTestCase() {
        QVERIFY(dir_.isValid());
        QString error;
        QVERIFY2(MarlinTranscript::load(MarlinTranscript::defaultPath(), transcript_, &error), qPrintable(error));
    }
    void init() {
        fw_ = std::make_unique<ScriptedFirmware>(transcript_, ScriptedFirmware::Options{});
        QString error;
        QVERIFY2(fw_->start(dir_.filePath(QStringLiteral("marlin")), &error), qPrintable(error));
    }
    void cleanup() { fw_.reset(); }

    void statusSaysWhatMarlinReported() {
        QString raw;
        QJsonObject s = status(&raw);
        QVERIFY2(!s.isEmpty(), qPrintable(raw));
        QCOMPARE(s["dialect"].toString(), QStringLiteral("Marlin 2.x delta"));
        QCOMPARE(s["protocolVersion"].toString(), QStringLiteral("1.0"));
        QVERIFY(s["firmware"].toString().startsWith(QLatin1String("Marlin bugfix-2.1.x")));
        QCOMPARE(s["homed"], QJsonValue(false));
        QCOMPARE(s["position"].toObject()["known"], QJsonValue(false));
        QVERIFY2(s["position"].toObject()["zMm"].isNull(), qPrintable(raw));
        QCOMPARE(s["switches"].toArray(), (QJsonArray{false, false, false}));

        int code = -1;
        DeltactlProcess::Outcome o = deltactl({QStringLiteral("status")}, &code);
        QVERIFY2(code == 0 &&
                     o.output.contains(QLatin1String("(dialect Marlin 2.x delta, protocol 1.0, plain framing)")),
                 qPrintable(o.output));
        QVERIFY2(o.output.contains(QLatin1String("switches: A open, B open, C open")), qPrintable(o.output));
    }

    void lackingCommandsAreRefusedBeforeSending() {
        const struct {
            QStringList args;
            const char* says;
        } cases[] = {
            {{"jog", "--runner", "0", "5"}, "this firmware has no single-runner jog (M1104)"},
            {{"grip", "90"}, "this firmware has no servo gripper (M280"},
            {{"pid", "get", "0"}, "this firmware has no column PID gains (M301"},
        };
        for (const auto& c : cases) {
            int code = -1;
            const DeltactlProcess::Outcome o = deltactl(c.args, &code, 30000);
            QVERIFY2(o.ended && code != 0 && o.output.contains(QLatin1String(c.says)), qPrintable(o.output));
            QVERIFY2(o.wallS < 4, qPrintable(QString::number(o.wallS))); // refused, not timed out
        }
        // Nothing of them reached the firmware: only the reads every connection makes.
        for (const QString& cmd : fw_->commands())
            QVERIFY2(cmd == "M115" || cmd == "M114" || cmd == "M119" || cmd == "M503", qPrintable(cmd));
        // A move before our homing is refused too (Marlin would take it).
        int code = -1;
        const DeltactlProcess::Outcome o =
            deltactl({"move", "0", "0", "100", "--profile", "robot"}, &code, 30000); // inside its own workspace
        QVERIFY2(code != 0 && o.output.contains(QLatin1String("not homed")), qPrintable(o.output));
        QVERIFY(!fw_->commands().join('\n').contains(QLatin1String("G1")));
    }

    void homeReadsThePositionAndTheSwitchesAfter() {
        int code = -1;
        DeltactlProcess::Outcome o = deltactl({QStringLiteral("home")}, &code);
        QVERIFY2(code == 0, qPrintable(o.output));
        QVERIFY2(o.output.contains(QLatin1String("250")), qPrintable(o.output));
        QVERIFY(fw_->commands().contains(QStringLiteral("G28")));
        // A new session: Marlin does not say it is homed, so for this one it is not; the switches are what it says.
        QString raw;
        const QJsonObject s = status(&raw);
        QVERIFY2(!s.isEmpty(), qPrintable(raw));
        QCOMPARE(s["homed"], QJsonValue(false));
        QCOMPARE(s["position"].toObject()["known"], QJsonValue(false));
        QCOMPARE(s["switches"].toArray(), (QJsonArray{true, true, true}));
    }

    // The 500-move job of device/tst_marlin_dialect, as a file run by deltactl on the robot's own profile
    // (its M503): streamed ahead on the oks' P/B, every line once, in order, within Marlin's command buffer.
    void aJobRunsAheadOnTheOksPandB() {
        QStringList job;
        for (int i = 0; i < 500; ++i) {
            const double a = i * 0.1, r = 10 + 0.1 * (i % 100);
            job << QStringLiteral("G1 X%1 Y%2 Z%3 F6000")
                       .arg(QString::number(r * std::cos(a), 'f', 2), QString::number(r * std::sin(a), 'f', 2),
                            QString::number(100 + (i % 7), 'f', 2));
        }
        const QString path = dir_.filePath(QStringLiteral("spiral.gcode"));
        QFile f(path);
        QVERIFY(f.open(QIODevice::WriteOnly | QIODevice::Truncate));
        f.write(("G90\n" + job.join('\n') + "\n").toLatin1());
        f.close();
        int code = -1;
        const DeltactlProcess::Outcome o = deltactl(
            {QStringLiteral("run"), path, QStringLiteral("--profile"), QStringLiteral("robot")}, &code, 120000);
        QVERIFY2(code == 0, qPrintable(o.output));
        // The fake's log: the job's moves, each once and in order, numbered one after the other.
        const std::vector<ScriptedFirmware::Taken>& taken = fw_->taken();
        std::vector<ScriptedFirmware::Taken> moves;
        for (const ScriptedFirmware::Taken& t : taken)
            if (t.command.startsWith(QLatin1String("G1 ")))
                moves.push_back(t);
        QCOMPARE(int(moves.size()), int(job.size()));
        int most = 0;
        for (int i = 0; i < int(job.size()); ++i) {
            QCOMPARE(moves[std::size_t(i)].command, job[i]);
            QCOMPARE(moves[std::size_t(i)].number, moves[0].number + i);
            most = std::max(most, moves[std::size_t(i)].inFlight);
        }
        QCOMPARE(fw_->framingRefusals(), 0);
        qInfo("deltactl run: 500 moves in %.2f s wall (deltactl start to end), at most %d lines in flight", o.wallS,
              most);
        QVERIFY2(most >= 2, qPrintable(QString::number(most)));
        QVERIFY2(most <= ScriptedFirmware::kCommandSlots, qPrintable(QString::number(most)));
    }
};

QTEST_GUILESS_MAIN(TstMarlinE2e)
#include "tst_marlin_e2e.moc"
