// Tests of the one atomic save (core/base/atomic_file): the file is replaced whole or left as it was, with the reason.
#include "core/base/atomic_file.h"

#include <QFile>
#include <QTemporaryDir>
#include <QtTest>

using namespace delta;

class TstAtomicFile : public QObject {
    Q_OBJECT
private slots:
    void writesAndReplaces();
    void unwritableDirectoryChangesNothing();
    void replacingADirectoryFailsAndCleansUp();
};

namespace {
QByteArray contents(const QString& path) {
    QFile f(path);
    return f.open(QIODevice::ReadOnly) ? f.readAll() : QByteArray("<missing>");
}
} // namespace

void TstAtomicFile::writesAndReplaces() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString path = dir.filePath("doc.json");
    QCOMPARE(QString::fromStdString(saveFileAtomically(path.toStdString(), "first\n")), QString());
    QCOMPARE(contents(path), QByteArray("first\n"));
    QCOMPARE(QString::fromStdString(saveFileAtomically(path.toStdString(), "second")), QString());
    QCOMPARE(contents(path), QByteArray("second"));
    QVERIFY(!QFile::exists(path + ".tmp"));
}

void TstAtomicFile::unwritableDirectoryChangesNothing() {
    const std::string err = saveFileAtomically("/nonexistent/dir/p.json", "x");
    QCOMPARE(QString::fromStdString(err),
             QString("cannot write /nonexistent/dir/p.json.tmp: No such file or directory"));
}

void TstAtomicFile::replacingADirectoryFailsAndCleansUp() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString path = dir.filePath("busy");
    QVERIFY(QDir(dir.path()).mkpath("busy/inside")); // a non-empty directory cannot be renamed over
    const std::string err = saveFileAtomically(path.toStdString(), "x");
    QVERIFY2(QString::fromStdString(err).startsWith("cannot replace " + path + ": "), err.c_str());
    QVERIFY(!QFile::exists(path + ".tmp"));
    QVERIFY(QFileInfo(path).isDir());
}

QTEST_APPLESS_MAIN(TstAtomicFile)
#include "tst_atomic_file.moc"
