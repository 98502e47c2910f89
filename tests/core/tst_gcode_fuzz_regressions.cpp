// Replays the fuzzers' seeds and past crashes (fuzz/corpus, fuzz/regressions) through the parser and SVG import in the
// normal build.
#include "core/program/gcode_parser.h"
#include "core/program/gcode_writer.h"
#include "core/program/svg_import.h"

#include <QDir>
#include <QtTest>

#include <fstream>
#include <sstream>

using namespace delta;

namespace {

QStringList inputs(const QString& target) {
    QStringList out;
    for (const char* folder : {"corpus", "regressions"}) {
        const QDir dir(QString(DELTA_SOURCE_DIR) + "/fuzz/" + folder + "/" + target);
        for (const QString& f : dir.entryList(QDir::Files, QDir::Name))
            if (f != "README.md")
                out << dir.filePath(f);
    }
    return out;
}

std::string readBytes(const QString& path) {
    std::ifstream in(path.toStdString(), std::ios::binary);
    std::ostringstream os;
    os << in.rdbuf();
    return os.str();
}

} // namespace

class TstGcodeFuzzRegressions : public QObject {
    Q_OBJECT
private slots:
    void gcode_data();
    void gcode();
    void svg_data();
    void svg();
};

void TstGcodeFuzzRegressions::gcode_data() {
    QTest::addColumn<QString>("path");
    const QStringList files = inputs("fuzz_gcode_parser");
    QVERIFY(files.size() >= 3);
    for (const QString& f : files)
        QTest::newRow(qPrintable(QFileInfo(f).fileName())) << f;
}

void TstGcodeFuzzRegressions::gcode() {
    QFETCH(QString, path);
    const std::string text = readBytes(path);
    GcodeOptions o;
    o.maxLineLength = 256;
    const GcodeParse whole = parseGcode(text, o);
    GcodeParser bytewise(o);
    for (char c : text)
        bytewise.feed(std::string_view(&c, 1));
    bytewise.finish();
    QCOMPARE(bytewise.errorCount(), whole.errorCount);
    QCOMPARE(QString::fromStdString(compareProgram(whole.program, bytewise.program(), 0)), QString());
    // Read back with the parser's default line limit, as fuzz_gcode_parser does (the writer's
    // "; " makes a comment that filled a 256-byte line one byte longer).
    GcodeOptions plain = o;
    plain.maxLineLength = GcodeOptions{}.maxLineLength;
    const GcodeParse again = parseGcode(toGcode(whole.program), plain);
    QVERIFY2(again.ok(), again.errorText().c_str());
}

void TstGcodeFuzzRegressions::svg_data() {
    QTest::addColumn<QString>("path");
    const QStringList files = inputs("fuzz_svg_import");
    QVERIFY(!files.isEmpty());
    for (const QString& f : files)
        QTest::newRow(qPrintable(QFileInfo(f).fileName())) << f;
}

void TstGcodeFuzzRegressions::svg() {
    QFETCH(QString, path);
    SvgImportOptions o;
    o.mmPerUnit = 1.0;
    o.toleranceMm = 0.5;
    const SvgImport r = importSvg(readBytes(path), o);
    if (r.sketch)
        QVERIFY(!flatten(*r.sketch, 0.5).empty() || r.sketch->shapes.empty());
    else
        QVERIFY(!r.errors.empty());
}

QTEST_GUILESS_MAIN(TstGcodeFuzzRegressions)
#include "tst_gcode_fuzz_regressions.moc"
