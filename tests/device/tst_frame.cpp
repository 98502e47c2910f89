// Tests of the wire framing: Marlin checksums, CRC-16 lines, reply classification, comment stripping.
#include "device/frame.h"

#include <QTest>

using namespace delta::device;

class TstFrame : public QObject {
    Q_OBJECT
private slots:
    void crcCheckValue() { QCOMPARE(crc16("123456789"), std::uint16_t(0x29B1)); }

    void plainFrame() {
        // XOR of "N1 M110 N0": computed by hand byte by byte.
        std::uint8_t cs = 0;
        for (char c : std::string("N1 M110 N0"))
            cs ^= std::uint8_t(c);
        QCOMPARE(framePlain(1, "M110 N0"), "N1 M110 N0*" + std::to_string(cs) + "\n");
        QCOMPARE(xorChecksum("N1 M110 N0"), cs);
    }

    void crcFrame() {
        const std::string f = frameCrc(42, "G1 X10 Y-5 Z100 F3000");
        QVERIFY(f.rfind("N42 G1 X10 Y-5 Z100 F3000^", 0) == 0);
        QCOMPARE(f.back(), '\n');
        const std::string body = f.substr(0, f.find('^'));
        char hex[5];
        std::snprintf(hex, sizeof hex, "%04X", unsigned(crc16(body)));
        QCOMPARE(f.substr(f.find('^') + 1, 4), std::string(hex));
        QVERIFY(f.size() <= kMaxWireLineBytes);
    }

    void replyCrc() {
        std::string_view text;
        const std::string line = withReplyCrc("ok N5 P15 B3");
        QCOMPARE(checkReplyCrc(line, text), CrcCheck::Valid);
        QCOMPARE(std::string(text), std::string("ok N5 P15 B3"));
        std::string bad = line;
        bad[3] = '6';
        QCOMPARE(checkReplyCrc(bad, text), CrcCheck::Invalid);
        QCOMPARE(checkReplyCrc("ok N5 P15 B3", text), CrcCheck::None);
        QCOMPARE(checkReplyCrc("ok N5^12", text), CrcCheck::Invalid);
        QCOMPARE(checkReplyCrc("ok N5^12G4", text), CrcCheck::Invalid);
    }

    void parse_data() {
        QTest::addColumn<QString>("line");
        QTest::addColumn<int>("kind");
        QTest::addColumn<int>("number");
        QTest::addColumn<int>("buffer");
        QTest::addColumn<QString>("text");
        QTest::addColumn<QString>("code");
        using K = Reply::Kind;
        QTest::newRow("bare ok") << "ok" << int(K::Ok) << -1 << -1 << ""
                                 << "";
        QTest::newRow("advanced ok") << "ok N12 P15 B3" << int(K::Ok) << 12 << 3 << ""
                                     << "";
        QTest::newRow("ok with cr") << "ok N7 P1 B0\r" << int(K::Ok) << 7 << 0 << ""
                                    << "";
        QTest::newRow("okay is text") << "okay" << int(K::Text) << -1 << -1 << "okay"
                                      << "";
        QTest::newRow("resend") << "Resend: 41" << int(K::Resend) << 41 << -1 << ""
                                << "";
        QTest::newRow("marlin rs") << "rs 9" << int(K::Resend) << 9 << -1 << ""
                                   << "";
        QTest::newRow("busy") << "echo:busy: processing" << int(K::Busy) << -1 << -1 << "processing"
                              << "";
        QTest::newRow("error") << "Error:not homed: send G28" << int(K::Error) << -1 << -1 << "not homed: send G28"
                               << "";
        QTest::newRow("alarm") << "Error:ALARM:LIMIT limit switch hit on column B" << int(K::Alarm) << -1 << -1
                               << "limit switch hit on column B"
                               << "LIMIT";
        QTest::newRow("action") << "//action:alarm ESTOP" << int(K::Action) << -1 << -1 << "ESTOP"
                                << "alarm";
        QTest::newRow("cancel") << "//action:cancel" << int(K::Action) << -1 << -1 << ""
                                << "cancel";
        QTest::newRow("start") << "start" << int(K::Start) << -1 << -1 << ""
                               << "";
        QTest::newRow("report") << "X:0.00 Y:0.00 Z:300.00 Count A:1 B:2 C:3" << int(K::Text) << -1 << -1
                                << "X:0.00 Y:0.00 Z:300.00 Count A:1 B:2 C:3"
                                << "";
    }
    void parse() {
        QFETCH(QString, line);
        QFETCH(int, kind);
        QFETCH(int, number);
        QFETCH(int, buffer);
        QFETCH(QString, text);
        QFETCH(QString, code);
        const Reply r = parseReply(line.toStdString());
        QCOMPARE(int(r.kind), kind);
        QCOMPARE(r.number, long(number));
        QCOMPARE(r.bufferFree, buffer);
        QCOMPARE(QString::fromStdString(r.text), text);
        QCOMPARE(QString::fromStdString(r.code), code);
    }

    void clean_data() {
        QTest::addColumn<QString>("in");
        QTest::addColumn<QString>("out");
        QTest::newRow("plain") << "G1 X1 Y2"
                               << "G1 X1 Y2";
        QTest::newRow("semicolon") << "G1 X1 ; go there M112"
                                   << "G1 X1";
        QTest::newRow("paren") << "G1 (move) X1"
                               << "G1  X1";
        QTest::newRow("only comment") << "; nothing"
                                      << "";
        QTest::newRow("blank") << "   \t "
                               << "";
        QTest::newRow("cr") << "G28\r"
                            << "G28";
    }
    void clean() {
        QFETCH(QString, in);
        QFETCH(QString, out);
        QCOMPARE(QString::fromStdString(cleanCommand(in.toStdString())), out);
    }

    void printable() {
        QVERIFY(isPrintableText("ok N1 P2 B3"));
        QVERIFY(!isPrintableText(std::string("ok\x85", 3)));
        QVERIFY(!isPrintableText(std::string("o\0k", 3)));
    }
};

QTEST_GUILESS_MAIN(TstFrame)
#include "tst_frame.moc"
