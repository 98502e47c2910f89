// The trace file (core/analysis/trace_csv.h): rows written and read back to the same numbers, unknown positions
// empty (never 0) both ways, and a bad file refused with its line, field and why.
#include "core/analysis/trace_csv.h"

#include <QtTest>

using delta::readTraceCsv;
using delta::TraceRow;

class TstTraceCsv : public QObject {
    Q_OBJECT
private slots:
    void writesAndReadsBack();
    void unknownPositionIsEmpty();
    void refusesBadFiles_data();
    void refusesBadFiles();
};

void TstTraceCsv::writesAndReadsBack() {
    std::vector<TraceRow> rows(3);
    rows[0] = {0.0, Eigen::Vector3d(1.25, -3.5, 20.0001), {100, 200, 300}, {101, 199, 300}};
    rows[1] = {0.005, std::nullopt, {-5, 0, 7}, {-5, 1, 7}};
    rows[2] = {0.015, Eigen::Vector3d(-0.00004, 0, 123.45678), {1, 2, 3}, {4, 5, 6}};
    const std::string text = delta::traceCsv(rows);
    QVERIFY(text.starts_with("t_s,x_mm,y_mm,z_mm,count_a,count_b,count_c,set_a,set_b,set_c\n"));
    const delta::TraceCsvRead back = readTraceCsv(text, "t.csv");
    QVERIFY2(back.ok(), back.error.toString().c_str());
    QCOMPARE(back.rows.size(), std::size_t(3));
    QCOMPARE(back.rows[1].tS, 0.005);
    QVERIFY(back.rows[0].posMm);
    QCOMPARE(back.rows[0].posMm->z(), 20.0001);
    QCOMPARE(back.rows[2].posMm->z(), 123.4568); // 0.1 µm
    QCOMPARE(back.rows[2].setpoints, (std::array<std::int32_t, 3>{4, 5, 6}));
    QCOMPARE(delta::knownSamples(back.rows).size(), std::size_t(2));
}

void TstTraceCsv::unknownPositionIsEmpty() {
    std::vector<TraceRow> rows(1);
    rows[0] = {0.25, std::nullopt, {1, 2, 3}, {1, 2, 3}};
    QCOMPARE(delta::traceCsv(rows), std::string(delta::traceCsvHeader()) + "\n0.25,,,,1,2,3,1,2,3\n");
    const delta::TraceCsvRead back = readTraceCsv(delta::traceCsv(rows), "t.csv");
    QVERIFY(back.ok());
    QVERIFY(!back.rows[0].posMm);
}

void TstTraceCsv::refusesBadFiles_data() {
    const QString h = QString::fromLatin1(delta::traceCsvHeader()) + "\n";
    QTest::addColumn<QString>("text");
    QTest::addColumn<QString>("error");
    QTest::newRow("empty") << ""
                           << "t.csv: empty file: no header row";
    QTest::newRow("header") << "t,x,y,z\n" << QString("t.csv:1: the header is not '%1'").arg(delta::traceCsvHeader());
    QTest::newRow("fields") << h + "0,1,2,3,4,5,6,7,8\n"
                            << "t.csv:2: expected 10 fields, got 9";
    QTest::newRow("time") << h + "x,1,2,3,4,5,6,7,8,9\n"
                          << "t.csv:2: t_s: not a finite number: 'x'";
    QTest::newRow("order") << h + "1,1,2,3,4,5,6,7,8,9\n1,1,2,3,4,5,6,7,8,9\n"
                           << "t.csv:3: t_s: not after the previous row's 1";
    QTest::newRow("half known") << h + "0,1,,3,4,5,6,7,8,9\n"
                                << "t.csv:2: y_mm: not a finite number: '' (x, y and z are all numbers, or all empty "
                                   "when unknown)";
    QTest::newRow("count") << h + "0,1,2,3,4,5.5,6,7,8,9\n"
                           << "t.csv:2: count_b: not a whole number of counts: '5.5'";
    QTest::newRow("blank row") << h + "0,1,2,3,4,5,6,7,8,9\n\n"
                               << "t.csv:3: an empty row";
}

void TstTraceCsv::refusesBadFiles() {
    QFETCH(QString, text);
    QFETCH(QString, error);
    const delta::TraceCsvRead r = readTraceCsv(text.toStdString(), "t.csv");
    QVERIFY(!r.ok());
    QVERIFY(r.rows.empty());
    QCOMPARE(QString::fromStdString(r.error.toString()), error);
}

QTEST_APPLESS_MAIN(TstTraceCsv)
#include "tst_trace_csv.moc"
