// JobResumeStore: a record saved is loaded back field for field (counts past 32 bits too); a record that cannot be
// read is refused with the file, the field (or the line and column of a syntax error) and why, and left as it was.
#include "device/job_resume.h"

#include <QFile>
#include <QJsonDocument>
#include <QJsonObject>
#include <QTemporaryDir>
#include <QTest>

using namespace delta::device;

namespace {

const QByteArray kSha = QByteArray(64, 'a');

JobResumeRecord sample() {
    JobResumeRecord r;
    r.file = QStringLiteral("/jobs/star.gcode");
    r.sha256 = kSha;
    r.tag = 4242;
    r.commandsBefore = 5000000000ull; // past 32 bits and past core's int range
    r.commandsTotal = 6000000000ull;
    r.firmware = QStringLiteral("DeltaFirmware 1.0");
    r.previousTag = 17;
    r.previousCommandsBefore = 12;
    return r;
}

QJsonObject sampleJson() {
    return QJsonObject{{"file", "/jobs/star.gcode"},
                       {"sha256", QString::fromLatin1(kSha)},
                       {"tag", 4242},
                       {"commandsBefore", 10},
                       {"commandsTotal", 20},
                       {"firmware", "DeltaFirmware 1.0"},
                       {"previousTag", 0},
                       {"previousCommandsBefore", 0}};
}

QByteArray edited(const QString& key, const QJsonValue& value) {
    QJsonObject o = sampleJson();
    if (value.isUndefined())
        o.remove(key);
    else
        o.insert(key, value);
    return QJsonDocument(o).toJson();
}

} // namespace

class TstJobResume : public QObject {
    Q_OBJECT

private slots:
    void savedRecordLoadsBack() {
        QTemporaryDir dir;
        const JobResumeStore store(dir.path());
        QVERIFY(store.save(sample()));
        QString error;
        const std::optional<JobResumeRecord> r = store.load(kSha, &error);
        QVERIFY2(error.isEmpty(), qPrintable(error));
        QVERIFY(r);
        const JobResumeRecord s = sample();
        QCOMPARE(r->file, s.file);
        QCOMPARE(r->sha256, s.sha256);
        QCOMPARE(r->tag, s.tag);
        QCOMPARE(r->commandsBefore, s.commandsBefore);
        QCOMPARE(r->commandsTotal, s.commandsTotal);
        QCOMPARE(r->firmware, s.firmware);
        QCOMPARE(r->previousTag, s.previousTag);
        QCOMPARE(r->previousCommandsBefore, s.previousCommandsBefore);

        store.remove(kSha);
        QVERIFY(!store.load(kSha, &error));
        QVERIFY2(error.isEmpty(), qPrintable(error)); // no record is not an error
    }

    void earlierWritersRecordLoads() {
        // The record as QJsonDocument wrote it before (the counts as doubles): still read, the counts whole.
        QTemporaryDir dir;
        const JobResumeStore store(dir.path());
        QJsonObject o = sampleJson();
        o.insert("commandsBefore", double(1234567));
        o.insert("commandsTotal", double(2345678));
        o.insert("previousCommandsBefore", double(0));
        QFile f(store.pathFor(kSha));
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write(QJsonDocument(o).toJson());
        f.close();
        QString error;
        const std::optional<JobResumeRecord> r = store.load(kSha, &error);
        QVERIFY2(r, qPrintable(error));
        QCOMPARE(r->commandsBefore, quint64(1234567));
        QCOMPARE(r->commandsTotal, quint64(2345678));
        QCOMPARE(r->tag, quint16(4242));
    }

    void badRecordNamesFieldAndWhy_data() {
        QTest::addColumn<QByteArray>("text");
        QTest::addColumn<QString>("expected"); // after "<path>"
        QTest::newRow("syntax") << QByteArray("{\"file\": \"x\",\n \"tag\": }\n")
                                << QStringLiteral(":2:9: invalid JSON");
        QTest::newRow("not an object") << QByteArray("[1, 2]")
                                       << QStringLiteral(": the record must be a JSON object, got an array");
        QTest::newRow("tag 0") << edited("tag", 0) << QStringLiteral(": tag: must be 1..65535, got 0");
        QTest::newRow("tag text") << edited("tag", "7")
                                  << QStringLiteral(": tag: must be a whole number >= 0, got a string");
        QTest::newRow("negative count") << edited("commandsBefore", -3)
                                        << QStringLiteral(": commandsBefore: must be a whole number >= 0, got -3");
        QTest::newRow("fractional count")
            << edited("commandsTotal", 2.5) << QStringLiteral(": commandsTotal: must be a whole number >= 0, got 2.5");
        QTest::newRow("missing total") << edited("commandsTotal", QJsonValue::Undefined)
                                       << QStringLiteral(": commandsTotal: missing");
        QTest::newRow("previous tag") << edited("previousTag", 70000)
                                      << QStringLiteral(": previousTag: must be 0..65535, got 70000");
        QTest::newRow("other job") << edited("sha256", "beef")
                                   << (QStringLiteral(": sha256: is 'beef', expected '") + QString::fromLatin1(kSha));
        QTest::newRow("unknown key") << edited("colour", "red") << QStringLiteral(": colour: unknown key");
        QTest::newRow("firmware number") << edited("firmware", 3)
                                         << QStringLiteral(": firmware: must be a string, got a number");
    }
    void badRecordNamesFieldAndWhy() {
        QFETCH(QByteArray, text);
        QFETCH(QString, expected);
        QTemporaryDir dir;
        const JobResumeStore store(dir.path());
        const QString path = store.pathFor(kSha);
        {
            QFile f(path);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write(text);
        }
        QString error;
        QVERIFY(!store.load(kSha, &error));
        QVERIFY2(error.startsWith(path + expected), qPrintable(error));
        QVERIFY2(error.endsWith(QStringLiteral("(not a valid resume record)")), qPrintable(error));
        QFile f(path); // changes nothing: the record is as it was
        QVERIFY(f.open(QIODevice::ReadOnly));
        QCOMPARE(f.readAll(), text);
    }
};

QTEST_GUILESS_MAIN(TstJobResume)
#include "tst_job_resume.moc"
