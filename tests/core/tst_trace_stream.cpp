// The trace stream (core/analysis/trace_stream.h): sample lines read exactly or refused with why, and sequence
// numbers unwrapped across 00 with every lost sample counted.
#include "core/analysis/trace_stream.h"

#include <QtTest>

using delta::parseTraceLine;
using delta::TraceSequence;

class TstTraceStream : public QObject {
    Q_OBJECT
private slots:
    void readsASampleLine();
    void refusesMalformedLines_data();
    void refusesMalformedLines();
    void unwrapsAcrossZero();
    void countsLostSamplesAndGaps();
    void aLateFirstSampleCountsTheOnesBefore();
    void aRepeatedNumberIs256Later();
};

void TstTraceStream::readsASampleLine() {
    const auto t = parseTraceLine("TR0A 120 -35 7 2 -1 0");
    QVERIFY(t);
    QCOMPARE(t->seq, 10);
    QCOMPARE(t->counts, (std::array<std::int32_t, 3>{120, -35, 7}));
    QCOMPARE(t->errorCounts, (std::array<std::int32_t, 3>{2, -1, 0}));
    QCOMPARE(t->setpoints(), (std::array<std::int32_t, 3>{122, -36, 7}));
    const auto u = parseTraceLine("TRFF 2147483647 0 0 0 0 -2147483647\r");
    QVERIFY(u);
    QCOMPARE(u->seq, 255);
    QCOMPARE(u->counts[0], 2147483647);
    QVERIFY(delta::isTraceLine("TRxx"));
    QVERIFY(!delta::isTraceLine("ok"));
}

void TstTraceStream::refusesMalformedLines_data() {
    QTest::addColumn<QString>("line");
    QTest::addColumn<QString>("why");
    QTest::newRow("lower hex") << "TR0a 1 2 3 4 5 6"
                               << "the sequence number is not two upper-case hex digits";
    QTest::newRow("one digit") << "TR1 1 2 3 4 5 6"
                               << "the sequence number is not two upper-case hex digits";
    QTest::newRow("five numbers") << "TR01 1 2 3 4 5"
                                  << "field dC: missing";
    QTest::newRow("seven numbers") << "TR01 1 2 3 4 5 6 7"
                                   << "more than six numbers";
    QTest::newRow("a fraction") << "TR01 1 2.5 3 4 5 6"
                                << "field B: not a whole number of counts";
    QTest::newRow("two spaces") << "TR01 1  2 3 4 5 6"
                                << "field B: not a whole number of counts";
    QTest::newRow("too large") << "TR01 1 2 3 4 5 99999999999"
                               << "field dC: not a whole number of counts";
    QTest::newRow("not a trace") << "echo:M1109 P5"
                                 << "not a trace line";
}

void TstTraceStream::refusesMalformedLines() {
    QFETCH(QString, line);
    QFETCH(QString, why);
    std::string got;
    QVERIFY(!parseTraceLine(line.toStdString(), &got));
    QCOMPARE(QString::fromStdString(got), why);
}

void TstTraceStream::unwrapsAcrossZero() {
    TraceSequence s;
    for (int k = 0; k < 600; ++k)
        QCOMPARE(s.take(k % 256), std::uint64_t(k));
    QCOMPARE(s.received(), std::uint64_t(600));
    QCOMPARE(s.lost(), std::uint64_t(0));
    QCOMPARE(s.gaps(), std::uint64_t(0));
}

void TstTraceStream::countsLostSamplesAndGaps() {
    TraceSequence s;
    QCOMPARE(s.take(0x00), std::uint64_t(0));
    QCOMPARE(s.take(0x01), std::uint64_t(1));
    QCOMPARE(s.take(0x04), std::uint64_t(4)); // 2, 3 lost
    QCOMPARE(s.take(0xFE), std::uint64_t(254));
    QCOMPARE(s.take(0x03), std::uint64_t(259)); // 255..258 lost across 00
    QCOMPARE(s.received(), std::uint64_t(5));
    QCOMPARE(s.lost(), std::uint64_t(2 + 249 + 4));
    QCOMPARE(s.gaps(), std::uint64_t(3));
    QCOMPARE(s.largestGap(), std::uint64_t(249));
}

void TstTraceStream::aLateFirstSampleCountsTheOnesBefore() {
    TraceSequence s;
    QCOMPARE(s.take(0x05), std::uint64_t(5)); // 0..4 never arrived
    QCOMPARE(s.lost(), std::uint64_t(5));
    QCOMPARE(s.gaps(), std::uint64_t(1));
}

void TstTraceStream::aRepeatedNumberIs256Later() {
    TraceSequence s;
    s.take(7);
    QCOMPARE(s.take(7), std::uint64_t(263));
    QCOMPARE(s.lost(), std::uint64_t(7 + 255));
}

QTEST_APPLESS_MAIN(TstTraceStream)
#include "tst_trace_stream.moc"
