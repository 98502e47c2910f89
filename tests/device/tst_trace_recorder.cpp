// TraceRecorder (device/trace_recorder.h) on the in-process simulated robot (the real firmware core and plant): the
// trace started and stopped with M1109, every sample at k × 5 ms with none lost across the sequence's wrap, positions
// unknown (never 0) before the homing and the forward kinematics of the counts after it, the last samples at rest
// the counts the robot reports; refusals before anything is sent; a malformed sample line counted, not recorded.
#include "device/robot_session.h"
#include "device/sim_transport.h"
#include "device/trace_recorder.h"

#include <QSignalSpy>
#include <QtTest>

#include <cmath>

using namespace delta;
using namespace delta::device;

class TstTraceRecorder : public QObject {
    Q_OBJECT
private slots:
    void recordsAcrossTheHoming();
    void refusesBeforeSending();
};

namespace {

bool connectSim(RobotSession& s) {
    SimTransport::Options o;
    o.config.instantMotion = true;
    QSignalSpy up(&s, &RobotSession::connected);
    if (!s.connectTransport(std::make_unique<SimTransport>(o)))
        return false;
    if (!up.wait(5000) && up.isEmpty())
        return false;
    return QTest::qWaitFor([&] { return s.protocol()->isIdle(); }, 5000);
}

bool await(const std::function<bool()>& f, int ms) {
    return QTest::qWaitFor(f, ms);
}

} // namespace

void TstTraceRecorder::recordsAcrossTheHoming() {
    RobotSession s(RobotProfile::thesisPrototype());
    QVERIFY(connectSim(s));
    QVERIFY(TraceRecorder::supported(s.firmware()));
    QCOMPARE(s.homed(), Homed::No);
    TraceRecorder rec(&s);
    QString startError = QStringLiteral("no answer");
    QVERIFY(rec.start(200, [&](const QString& e) { startError = e; }));
    QVERIFY(await([&] { return startError != QLatin1String("no answer"); }, 5000));
    QCOMPARE(startError, QString());
    QVERIFY(rec.running());
    QCOMPARE(rec.periodMs(), 5.0);
    QVERIFY(await([&] { return rec.rows().size() >= 300; }, 20000));
    QVERIFY(s.home());
    QVERIFY(await([&] { return s.settled() && s.homed() == Homed::Yes; }, 60000));
    const std::size_t atHome = rec.rows().size();
    QVERIFY(await([&] { return rec.rows().size() >= atHome + 300; }, 20000));
    QVERIFY(s.requestPosition());
    QVERIFY(await([&] { return s.settled(); }, 5000));
    QString stopError = QStringLiteral("no answer");
    QVERIFY(rec.stop([&](const QString& e) { stopError = e; }));
    QVERIFY(await([&] { return stopError != QLatin1String("no answer"); }, 5000));
    QCOMPARE(stopError, QString());
    QVERIFY(!rec.running());

    const std::vector<TraceRow>& rows = rec.rows();
    // The firmware drops a sample rather than wait when its transmit buffer is busy (docs/protocol.md, Trace): on a
    // loaded machine the in-process robot can catch up several ticks at once and drop one. Every sample is either
    // received or counted lost, and losses stay rare.
    const std::uint64_t lost = rec.sequence().lost();
    QCOMPARE(rec.sequence().received(), std::uint64_t(rows.size()));
    QVERIFY(rec.sequence().last());
    QCOMPARE(*rec.sequence().last() + 1, rec.sequence().received() + lost);
    QVERIFY2(lost * 100 <= rows.size(), qPrintable(QStringLiteral("%1 of %2 lost").arg(lost).arg(rows.size())));
    QCOMPARE(rec.malformed(), std::size_t(0));
    QVERIFY(rows.size() > 600); // past 256: the sequence number wrapped at least twice
    const Kinematics& k = s.kinematics();
    std::size_t unknown = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        // Sample k at k * 5 ms: a whole number of periods, later than the one before (by more after a loss).
        const double index = rows[i].tS / 0.005;
        const auto whole = static_cast<std::uint64_t>(std::llround(index));
        QVERIFY2(std::fabs(index - double(whole)) < 1e-6 && whole >= i && whole <= i + lost,
                 qPrintable(QString::number(i)));
        QVERIFY2(i == 0 || rows[i].tS > rows[i - 1].tS, qPrintable(QString::number(i)));
        if (!rows[i].posMm) {
            ++unknown;
            QVERIFY2(i < atHome, qPrintable(QString::number(i))); // unknown only before the homing ended
            continue;
        }
        const auto fk = k.forwardCounts({rows[i].counts[0], rows[i].counts[1], rows[i].counts[2]});
        QVERIFY(fk);
        QVERIFY((*fk - *rows[i].posMm).norm() < 1e-9);
    }
    QVERIFY(unknown >= 300);
    QCOMPARE(rec.unknownPositions(), unknown);
    // At rest after the homing: the last sample is what the robot reports, within the PID's dither.
    const TraceRow& last = rows.back();
    for (int c = 0; c < 3; ++c)
        QVERIFY2(std::abs(last.counts[std::size_t(c)] - s.position().counts[std::size_t(c)]) <= 2,
                 qPrintable(QString("column %1: %2 vs %3")
                                .arg(c)
                                .arg(last.counts[std::size_t(c)])
                                .arg(s.position().counts[std::size_t(c)])));
    QVERIFY(last.posMm);
    QVERIFY((*last.posMm - Eigen::Vector3d(s.position().xMm, s.position().yMm, s.position().zMm)).norm() < 0.1);
    // After the stop nothing more is recorded.
    const std::size_t n = rows.size();
    QTest::qWait(200);
    QCOMPARE(rec.rows().size(), n);
    QVERIFY2(rec.summary().startsWith(QStringLiteral("%1 samples at 5 ms, %2 lost").arg(n).arg(lost)),
             qPrintable(rec.summary()));
}

void TstTraceRecorder::refusesBeforeSending() {
    RobotSession s(RobotProfile::thesisPrototype());
    TraceRecorder rec(&s);
    QCOMPARE(rec.start(100).kind(), Failure::Refused); // not connected
    QVERIFY(connectSim(s));
    const std::uint64_t sent = s.protocol()->stats().linesSent;
    const Result zero = rec.start(0), over = rec.start(201);
    QCOMPARE(zero.kind(), Failure::BadArgument);
    QCOMPARE(zero.message(), QStringLiteral("cannot trace at 0 Hz: this firmware traces at 1..200 Hz; nothing sent"));
    QCOMPARE(over.kind(), Failure::BadArgument);
    QCOMPARE(s.protocol()->stats().linesSent, sent);
    QVERIFY(!rec.running());
    // The rate comes from the firmware's own Cap:TRACE_MAX_HZ (the host build's is the protocol's 200);
    // a firmware with a lower one (the Mega's) is traced at that when the user chose no rate.
    QCOMPARE(s.firmware().traceMaxHz, 200);
    FirmwareInfo slow = s.firmware();
    slow.traceMaxHz = 25;
    QCOMPARE(TraceRecorder::maxHz(slow), 25);
    QCOMPARE(TraceRecorder::defaultHz(slow, 100), 25);
    QCOMPARE(TraceRecorder::defaultHz(s.firmware(), 100), 100);
    slow.traceMaxHz = 0; // not reported (an older firmware): the protocol's highest
    QCOMPARE(TraceRecorder::maxHz(slow), 200);
    QVERIFY(rec.start(50));
    QCOMPARE(rec.start(50).kind(), Failure::Refused); // one at a time
    QVERIFY(await([&] { return rec.rows().size() >= 5; }, 10000));
    rec.take(QStringLiteral("TR0g 1 2 3 4 5 6"));
    QCOMPARE(rec.malformed(), std::size_t(1));
    QVERIFY(rec.firstMalformed().contains(QStringLiteral("two upper-case hex digits")));
    QVERIFY(rec.stop());
    QVERIFY(await([&] { return !rec.running(); }, 5000));
}

QTEST_MAIN(TstTraceRecorder)
#include "tst_trace_recorder.moc"
