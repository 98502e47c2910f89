// One protocol scenario run against deltasim and against the Mega 2560 .elf in simavr: settings, limit hit, home, move
// to (0, 0, 100), step capture, emergency stop.
//
// Both targets get the same lines and the same checks; the emulated Mega runs the exact binary
// that would be flashed (firmware/boards/simavr). The reach check is per column: the runner's
// count against IK of (0, 0, 100) with the firmware's own geometry (M503), within the motion
// tolerance T of M1106 plus one count of quantisation. The Mega row also prints the control
// tick's cycle statistics while the planner runs (docs/performance.md).
#include "fil_link.h"

#include "core/portable/crc16.h"
#include "core/portable/delta_kinematics.h"
#include "core/portable/protocol.h"

#include <QFile>
#include <QTest>

#include <cmath>

using delta::fil::FirmwareLink;

namespace {

constexpr int kSecond = 1000;

struct Target {
    QString program;
    QStringList args;
    double timeScale; // wall time per simulated second, for the timeouts
    QString statsFile;
};

// "echo:M665 C0 X0.000 Y150.000 H520.000 L230.000 K61.3497 ..." → column geometry and counts/mm.
bool parseGeometry(const QStringList& lines, delta::portable::Geometry<double>& g, double countsPerMm[3],
                   int& tolerance) {
    int seen = 0;
    tolerance = -1;
    const QRegularExpression m665("^echo:M665 C(\\d) X(\\S+) Y(\\S+) H(\\S+) L(\\S+) K(\\S+)");
    const QRegularExpression m1106("^echo:M1106 T(\\d+)");
    for (const QString& l : lines) {
        const auto m = m665.match(l);
        if (m.hasMatch()) {
            const int c = m.captured(1).toInt();
            if (c < 0 || c > 2)
                continue;
            g.column[c].axisX = m.captured(2).toDouble();
            g.column[c].axisY = m.captured(3).toDouble();
            g.column[c].heightMm = m.captured(4).toDouble();
            g.column[c].linkMm = m.captured(5).toDouble();
            countsPerMm[c] = m.captured(6).toDouble();
            seen |= 1 << c;
        }
        const auto t = m1106.match(l);
        if (t.hasMatch())
            tolerance = t.captured(1).toInt();
    }
    return seen == 7 && tolerance >= 0;
}

// "X:0.00 Y:0.00 Z:100.00 Count A:1 B:2 C:3" → counts.
bool parseCounts(const QString& line, long counts[3]) {
    const auto m = QRegularExpression("Count A:(-?\\d+) B:(-?\\d+) C:(-?\\d+)").match(line);
    if (!m.hasMatch())
        return false;
    for (int c = 0; c < 3; ++c)
        counts[c] = m.captured(c + 1).toLong();
    return true;
}

QString readFile(const QString& path) {
    QFile f(path);
    return f.open(QIODevice::ReadOnly) ? QString::fromLatin1(f.readAll()) : QString();
}

} // namespace

class TstFilProtocol : public QObject {
    Q_OBJECT

private slots:
    void scenario_data();
    void scenario();
};

void TstFilProtocol::scenario_data() {
    QTest::addColumn<QString>("program");
    QTest::addColumn<QStringList>("args");
    QTest::addColumn<double>("timeScale");
    QTest::addColumn<bool>("mega");
    QTest::newRow("deltasim") << QString() << QStringList{"--speed", "4"} << 1.0 << false; // DeltasimProcess
    QTest::newRow("mega2560-simavr") << QString(DELTA_FIL_EXE)
                                     << QStringList{"--elf", DELTA_MEGA_ELF, "--max-wall-s", "500"} << 1.5 << true;
}

void TstFilProtocol::scenario() {
    QFETCH(QString, program);
    QFETCH(QStringList, args);
    QFETCH(double, timeScale);
    QFETCH(bool, mega);
    QVERIFY2(!mega || QFile::exists(program), qPrintable(program + " not built"));
    QVERIFY2(!mega || QFile::exists(DELTA_MEGA_ELF), "the Mega .elf is not built: " DELTA_MEGA_ELF);

    QTemporaryDir dir;
    const QString stats = dir.filePath("stats.txt");
    if (mega)
        args << "--stats" << stats;
    auto ms = [timeScale](double simSeconds) {
        return static_cast<int>(simSeconds * kSecond * timeScale) + 5 * kSecond;
    };

    FirmwareLink link;
    QString why;
    QVERIFY2(mega ? link.start(program, args, &why) : link.startDeltasim(args, &why), qPrintable(why));
    auto dump = qScopeGuard([&] {
        if (QTest::currentTestFailed())
            qWarning().noquote() << "---- conversation ----\n" << link.log();
    });

    // Identity and settings, once the firmware has said it is up (bytes sent while a board boots
    // are lost, on the real Mega as in the emulator).
    QVERIFY(!link.waitFor(QRegularExpression("^start$"), ms(10)).isEmpty());
    QVERIFY(link.command("M115", ms(5)).startsWith("ok"));
    QVERIFY(link.lines().join('\n').contains("FIRMWARE_NAME:DeltaStudio"));
    // The board's highest trace rate as it advertises it (the Mega's is lower than the host's) is the
    // highest M1109 S it takes: one more is refused, nothing started.
    const QStringList most = link.lines().filter(QRegularExpression("^Cap:TRACE_MAX_HZ:\\d+$"));
    QVERIFY2(most.size() == 1, qPrintable(link.lines().join('\n')));
    const int maxHz = most.first().section(':', 2).toInt();
    QVERIFY2(maxHz >= 1 && maxHz <= delta::portable::protocol::kTraceMaxHz, qPrintable(most.first()));
    QVERIFY(link.command(QStringLiteral("M1109 S%1").arg(maxHz).toLatin1(), ms(5)).startsWith("ok"));
    QVERIFY(link.command("M1109 S0", ms(5)).startsWith("ok"));
    link.lines().clear();
    link.command(QStringLiteral("M1109 S%1").arg(maxHz + 1).toLatin1(), ms(5));
    QVERIFY2(!link.lines().filter(QRegularExpression("^Error:M1109: S must be 0\\.\\.\\d+")).isEmpty(),
             qPrintable(link.lines().join('\n')));
    link.lines().clear();
    QVERIFY(link.command("M503", ms(5)).startsWith("ok"));
    delta::portable::Geometry<double> g{};
    double countsPerMm[3] = {0, 0, 0};
    int tolerance = -1;
    QVERIFY2(parseGeometry(link.lines(), g, countsPerMm, tolerance), qPrintable(link.lines().join('\n')));

    // Settings survive a store and load (EEPROM on the Mega), then the factory defaults return.
    QVERIFY(link.command("M301 C1 P11 I50 D0.25", ms(5)).startsWith("ok"));
    link.lines().clear();
    QVERIFY(link.command("M500", ms(10)).startsWith("ok"));
    QVERIFY2(link.lines().contains("echo:settings stored"), qPrintable(link.lines().join('\n')));
    QVERIFY(link.command("M502", ms(5)).startsWith("ok"));
    link.lines().clear();
    QVERIFY(link.command("M501", ms(5)).startsWith("ok"));
    QVERIFY(link.command("M503", ms(5)).startsWith("ok"));
    QVERIFY2(link.lines().contains("echo:settings loaded"), qPrintable(link.lines().join('\n')));
    QVERIFY2(link.lines().filter("echo:M301 C1 P11.0000 I50.0000 D0.2500").size() == 1,
             qPrintable(link.lines().join('\n')));
    QVERIFY(link.command("M502", ms(5)).startsWith("ok"));

    // Hit a limit: unhomed, jog column B up into its switch (4 mm/s from 60 mm below it). The
    // alarm, its host action and the jog's own "Error:M1104 failed" + ok may come in either order.
    link.lines().clear();
    link.send("M1104 C1 D-80 F240");
    QVERIFY2(link.waitForAll({QRegularExpression("^Error:ALARM:LIMIT .* on column B$"),
                              QRegularExpression("^//action:alarm LIMIT$"), QRegularExpression("^Error:M1104 failed"),
                              QRegularExpression("^ok\\b")},
                             ms(40)),
             "expected a LIMIT alarm on column B, the jog's failure and its ok");
    QVERIFY(link.command("M999", ms(5)).startsWith("ok"));

    // Home.
    const QString homed = link.command("G28", ms(130));
    QVERIFY2(homed.startsWith("ok"), qPrintable("G28: " + homed));
    link.lines().clear();
    QVERIFY(link.command("M119", ms(5)).startsWith("ok"));

    // Move to (0, 0, 100) and check every runner against IK.
    if (mega)
        link.signal(SIGUSR1); // tick statistics: the planner running from here
    QVERIFY(link.command("G1 X0 Y0 Z100 F3000", ms(5)).startsWith("ok"));
    const QString done = link.command("M400", ms(120));
    QVERIFY2(done.startsWith("ok"), qPrintable("M400: " + done));
    if (mega)
        link.signal(SIGUSR2);
    link.lines().clear();
    QVERIFY(link.command("M114", ms(5)).startsWith("ok"));
    QString position;
    for (const QString& l : link.lines())
        if (l.contains("Count A:"))
            position = l;
    long counts[3];
    QVERIFY2(parseCounts(position, counts), qPrintable(position));
    double drop[3];
    QVERIFY(delta::portable::inverse(g, 0.0, 0.0, 100.0, drop));
    for (int c = 0; c < 3; ++c) {
        const long expected = std::lround(drop[c] * countsPerMm[c]);
        const long error = counts[c] - expected;
        qInfo("column %c: %ld counts, IK of (0, 0, 100) %ld, error %ld (%.4f %% of the drop)", 'A' + c, counts[c],
              expected, error, 100.0 * static_cast<double>(error) / static_cast<double>(expected));
        QVERIFY2(std::labs(error) <= tolerance + 1,
                 qPrintable(QString("column %1 off by %2 counts").arg(c).arg(error)));
    }

    // Step response of column A: 512 ms, a sample every 8 ticks, CRC checked.
    link.lines().clear();
    const QString captured = link.command("M1101 C0 S200 T512 R8", ms(20));
    QVERIFY2(captured.startsWith("ok"), qPrintable("M1101: " + captured));
    QStringList samples;
    QString begin, end;
    for (const QString& l : link.lines()) {
        if (l.startsWith("CAP:BEGIN"))
            begin = l;
        else if (l.startsWith("CAP:END"))
            end = l;
        else if (l.startsWith("CAP:"))
            samples << l;
    }
    // N samples DT µs apart cover the 512 ms asked for, whatever the board's tick rate.
    const auto head = QRegularExpression("^CAP:BEGIN C0 N(\\d+) DT(\\d+) S200$").match(begin);
    QVERIFY2(head.hasMatch(), qPrintable(begin));
    const int n = head.captured(1).toInt(), dtUs = head.captured(2).toInt();
    QVERIFY2(n >= 16 && std::abs(n * dtUs - 512000) < dtUs, qPrintable(begin));
    QCOMPARE(samples.size(), n);
    uint16_t crc = delta::portable::kCrc16Init;
    for (const QString& s : samples) {
        const QByteArray b = s.toLatin1();
        crc = delta::portable::crc16Ccitt(b.constData(), static_cast<size_t>(b.size()), crc);
    }
    QCOMPARE(end, QString("CAP:END CRC") + QString("%1").arg(crc, 4, 16, QChar('0')).toUpper());
    const QStringList last = samples.last().mid(4).split(',');
    QCOMPARE(last.size(), 5);
    const long lastSetpoint = last[2].toLong(), lastPosition = last[3].toLong();
    QVERIFY2(std::labs(lastSetpoint - lastPosition) < 100, qPrintable("step not followed: " + samples.last()));

    // Emergency stop in the middle of a move: alarm at once, runners stop.
    QVERIFY(link.command("G1 X0 Y0 Z160 F3000", ms(5)).startsWith("ok"));
    QTest::qWait(static_cast<int>(2 * kSecond * timeScale));
    link.lines().clear();
    link.send("M112");
    QVERIFY2(link.waitForAll({QRegularExpression("^Error:ALARM:ESTOP"), QRegularExpression("^//action:alarm ESTOP$"),
                              QRegularExpression("^ok\\b")},
                             ms(2)),
             "expected the ESTOP alarm and M112's ok");
    link.lines().clear();
    QVERIFY(link.command("M114", ms(5)).startsWith("ok"));
    long before[3], after[3];
    QVERIFY(parseCounts(link.lines().filter("Count A:").value(0), before));
    QTest::qWait(static_cast<int>(kSecond * timeScale));
    link.lines().clear();
    QVERIFY(link.command("M114", ms(5)).startsWith("ok"));
    QVERIFY(parseCounts(link.lines().filter("Count A:").value(0), after));
    for (int c = 0; c < 3; ++c)
        QVERIFY2(std::labs(after[c] - before[c]) <= 30,
                 qPrintable(QString("column %1 still moving after M112").arg(c)));
    const QString refused = link.command("G1 Z150", ms(5));
    QVERIFY2(refused.startsWith("Error:"), qPrintable("motion during an alarm: " + refused));
    QVERIFY(link.command("M999", ms(5)).startsWith("ok"));

    if (mega) {
        const QString s = readFile(stats);
        qInfo().noquote() << "Mega control tick while the planner ran (G1 to M400):\n" << s;
        QVERIFY2(s.contains("tick_count="), "no tick statistics from the harness");
    }
}

QTEST_GUILESS_MAIN(TstFilProtocol)
#include "tst_fil_protocol.moc"
