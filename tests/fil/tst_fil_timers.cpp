// The Mega's timer allocation at its pins, in simavr: servo pulses (Timer1) and the three motor PWMs (Timer4) run
// together, each as commanded.
//
// The thesis' Mega computed wrong values once the Arduino Servo library took the timers the motor
// PWM used (§7). Here the bring-up build of the same board code (firmware/boards/common/
// bringup_app.cpp) drives all four outputs at once; the harness times every pin edge in CPU
// cycles (16 per µs) and the plant turns the runners, so the encoders must count too.
#include "fil_link.h"

#include <QFile>
#include <QTest>

#include <csignal>

using delta::fil::FirmwareLink;

namespace {

QMap<QString, qint64> readStats(const QString& path) {
    QMap<QString, qint64> out;
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly))
        return out;
    for (const QByteArray& line : f.readAll().split('\n')) {
        const qsizetype eq = line.indexOf('=');
        if (eq > 0)
            out[QString::fromLatin1(line.left(eq))] = line.mid(eq + 1).toDouble();
    }
    return out;
}

} // namespace

class TstFilTimers : public QObject {
    Q_OBJECT

private slots:
    void servoAndMotorPwmCoexist_data();
    void servoAndMotorPwmCoexist();
};

void TstFilTimers::servoAndMotorPwmCoexist_data() {
    QTest::addColumn<int>("servoUs");
    QTest::addColumn<int>("dutyA");
    QTest::addColumn<int>("dutyB");
    QTest::addColumn<int>("dutyC");
    QTest::newRow("gripper open, mixed directions") << 1000 << 150 << -200 << 130;
    QTest::newRow("gripper closed, all up") << 2000 << -180 << -160 << -220;
}

void TstFilTimers::servoAndMotorPwmCoexist() {
    QFETCH(int, servoUs);
    QFETCH(int, dutyA);
    QFETCH(int, dutyB);
    QFETCH(int, dutyC);
    QVERIFY2(QFile::exists(DELTA_MEGA_BRINGUP_ELF), "the Mega bring-up .elf is not built: " DELTA_MEGA_BRINGUP_ELF);
    QTemporaryDir dir;
    const QString stats = dir.filePath("stats.txt");
    FirmwareLink link;
    QString why;
    QVERIFY2(
        link.start(DELTA_FIL_EXE, {"--elf", DELTA_MEGA_BRINGUP_ELF, "--stats", stats, "--max-wall-s", "120"}, &why),
        qPrintable(why));
    QVERIFY(!link.waitFor(QRegularExpression("^bringup mega2560"), 10000).isEmpty());
    QCOMPARE(link.command(QByteArray("S ") + QByteArray::number(servoUs), 10000), QString("ok"));
    QCOMPARE(link.command("E", 10000), QString("ok"));
    QCOMPARE(link.command(QByteArray("D ") + QByteArray::number(dutyA) + ' ' + QByteArray::number(dutyB) + ' ' +
                              QByteArray::number(dutyC),
                          10000),
             QString("ok"));
    QTest::qWait(2000);
    link.lines().clear();
    QCOMPARE(link.command("Q", 10000), QString("ok"));
    const QString q = link.lines().filter(QRegularExpression("^Q t=")).value(0);
    link.signal(SIGUSR2);
    QTest::qWait(500);
    const auto s = readStats(stats);
    QVERIFY2(!s.isEmpty(), "no statistics from the harness");
    qInfo().noquote() << q;

    // Servo: a pulse of servoUs every 20 ms (Timer1, 0.5 µs resolution).
    QVERIFY(s["servo_edges"] > 100);
    QVERIFY2(qAbs(s["servo_high_cycles"] - servoUs * 16) <= 16, qPrintable(QString::number(s["servo_high_cycles"])));
    QVERIFY2(qAbs(s["servo_period_cycles"] - 320000) <= 16, qPrintable(QString::number(s["servo_period_cycles"])));

    // Motor PWM: 8-bit fast PWM at clk/8, period 2048 cycles, high for |duty| + 1 counts of 8 cycles.
    const int duty[3] = {dutyA, dutyB, dutyC};
    const char* names[3] = {"A", "B", "C"};
    for (int c = 0; c < 3; ++c) {
        const qint64 high = s[QString("pwm%1_high_cycles").arg(names[c])];
        const qint64 period = s[QString("pwm%1_period_cycles").arg(names[c])];
        const qint64 expected = (qAbs(duty[c]) + 1) * 8;
        qInfo("column %s: duty %d, PWM high %lld of %lld cycles (expected %lld)", names[c], duty[c], high, period,
              expected);
        QVERIFY2(qAbs(period - 2048) <= 8, qPrintable(QString("period %1").arg(period)));
        QVERIFY2(qAbs(high - expected) <= 16, qPrintable(QString("high %1").arg(high)));
    }

    // The plant moved the runners the commanded way: the encoder interrupts counted.
    const auto m = QRegularExpression("c=(-?\\d+),(-?\\d+),(-?\\d+)").match(q);
    QVERIFY2(m.hasMatch(), qPrintable(q));
    for (int c = 0; c < 3; ++c) {
        const long count = m.captured(c + 1).toLong();
        QVERIFY2((duty[c] > 0 && count > 20) || (duty[c] < 0 && count < -20),
                 qPrintable(QString("column %1 counted %2 at duty %3").arg(names[c]).arg(count).arg(duty[c])));
    }
}

QTEST_GUILESS_MAIN(TstFilTimers)
#include "tst_fil_timers.moc"
