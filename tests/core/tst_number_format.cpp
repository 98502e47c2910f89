// Tests of the one number formatter (core/base/number_format): shortest fixed-point text, no trailing zeros, no "-0".
#include "core/base/number_format.h"
#include "core/profile/profile_text.h"

#include <QtTest>

#include <cmath>
#include <limits>

using namespace delta;

class TstNumberFormat : public QObject {
    Q_OBJECT
private slots:
    void shortest_data();
    void shortest();
    void appendsWithoutTemporary();
    void profileText();
};

void TstNumberFormat::shortest_data() {
    QTest::addColumn<double>("value");
    QTest::addColumn<int>("decimals");
    QTest::addColumn<QString>("text");
    QTest::newRow("whole") << 3.0 << 3 << "3";
    QTest::newRow("half") << 12.5 << 3 << "12.5";
    QTest::newRow("negative") << -12.25 << 3 << "-12.25";
    QTest::newRow("rounded") << 1.23456 << 3 << "1.235";
    QTest::newRow("tiny negative is 0") << -0.0001 << 3 << "0";
    QTest::newRow("negative zero") << -0.0 << 3 << "0";
    QTest::newRow("zero") << 0.0 << 3 << "0";
    QTest::newRow("wire, 4 decimals") << 0.12345678 << 4 << "0.1235";
    QTest::newRow("wire, -0.00001") << -0.00001 << 4 << "0";
    QTest::newRow("feed") << 360.0 << 4 << "360";
    QTest::newRow("one decimal") << 155.94 << 1 << "155.9";
    QTest::newRow("one decimal, .0 dropped") << 231.04 << 1 << "231";
    QTest::newRow("no decimals") << 2.6 << 0 << "3";
    QTest::newRow("large") << 1e20 << 2 << "100000000000000000000";
    QTest::newRow("nan") << std::numeric_limits<double>::quiet_NaN() << 3 << "nan";
    QTest::newRow("inf") << std::numeric_limits<double>::infinity() << 3 << "inf";
    QTest::newRow("-inf") << -std::numeric_limits<double>::infinity() << 3 << "-inf";
}

void TstNumberFormat::shortest() {
    QFETCH(double, value);
    QFETCH(int, decimals);
    QFETCH(QString, text);
    QCOMPARE(QString::fromStdString(formatNumber(value, decimals)), text);
}

void TstNumberFormat::appendsWithoutTemporary() {
    std::string s = "X";
    appendNumber(s, -1.5);
    s += " Y";
    appendNumber(s, 2.0004, 3);
    QCOMPARE(QString::fromStdString(s), QString("X-1.5 Y2"));
}

void TstNumberFormat::profileText() {
    QCOMPARE(QString::fromStdString(text::num(-3.0)), QString("-3"));
    QCOMPARE(QString::fromStdString(text::num(-0.04)), QString("0"));
    QCOMPARE(QString::fromStdString(text::mm(155.94)), QString("155.9 mm"));
    QCOMPARE(QString::fromStdString(text::deg(75.0 * 3.141592653589793 / 180.0)), QString("75°"));
}

QTEST_APPLESS_MAIN(TstNumberFormat)
#include "tst_number_format.moc"
