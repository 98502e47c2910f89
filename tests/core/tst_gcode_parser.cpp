// Tests of the streaming G-code parser: words, modes, arcs, streaming, and every error path with its exact message.
#include "core/program/gcode_parser.h"
#include "core/program/gcode_writer.h"

#include <QtTest>

#include <cmath>
#include <numbers>
#include <sstream>

using namespace delta;

namespace {

GcodeOptions testOptions() {
    GcodeOptions o;
    o.startMm = {0, 0, 0};
    o.homeMm = {0, 0, 340};
    return o;
}

GcodeParse parse(const std::string& text, GcodeOptions o = testOptions()) {
    return parseGcode(std::string_view(text), o);
}

std::string firstError(const GcodeParse& p) {
    return p.errors.empty() ? std::string("<no error>") : p.errors.front().toString();
}

std::vector<const Step*> moves(const Program& p) {
    std::vector<const Step*> out;
    for (const Step& s : p.steps)
        if (s.isMove())
            out.push_back(&s);
    return out;
}

} // namespace

// std::string comparisons that print both sides on failure.
#define QCOMPARE_STR(actual, expected) QCOMPARE(QString::fromStdString(actual), QString::fromStdString(expected))

class TstGcodeParser : public QObject {
    Q_OBJECT
private slots:
    void basicMoves();
    void caseAndSpacing();
    void relativeInchesAndOffsets();
    void homeDwellGripperPen();
    void commentsAndLineNumbers();
    void checksumAccepted();
    void lineNumberSequence();
    void endOfProgram();
    void errorLineChangesNothing();
    void streamingMatchesWhole();
    void istreamChunks();
    void longLineInChunks();
    void fullLengthCommentWrittenBack();
    void arcsWithinTolerance_data();
    void arcsWithinTolerance();
    void arcByRadius();
    void lastLineArcAndMode();
    void errors_data();
    void errors();
    void errorLimit();
};

void TstGcodeParser::basicMoves() {
    const GcodeParse p = parse("G21 G90\nG0 X10 Y20 Z30 F6000\nG1 X15 F600\nY25\n");
    QVERIFY2(p.ok(), p.errorText().c_str());
    const auto m = moves(p.program);
    QCOMPARE(m.size(), std::size_t(3));
    QVERIFY(m[0]->rapid);
    QCOMPARE(m[0]->target, Eigen::Vector3d(10, 20, 30));
    QCOMPARE(m[0]->feedMmPerS, 100.0);
    QCOMPARE(m[0]->line, 2u);
    QVERIFY(!m[1]->rapid);
    QCOMPARE(m[1]->target, Eigen::Vector3d(15, 20, 30));
    QCOMPARE(m[1]->feedMmPerS, 10.0);
    // Modal G1 continues on a line with only coordinates.
    QVERIFY(!m[2]->rapid);
    QCOMPARE(m[2]->target, Eigen::Vector3d(15, 25, 30));
    QCOMPARE(m[2]->line, 4u);
}

void TstGcodeParser::caseAndSpacing() {
    const GcodeParse a = parse("g1x10.5y-2f600z+3\n");
    const GcodeParse b = parse("G1 X 10.5 Y -2 F 600 Z 3\n");
    const GcodeParse c = parse("\tG01   X10.50  Y-2.  F600. Z.3e1\n"); // 'e1' is a word: must fail
    QVERIFY2(a.ok(), a.errorText().c_str());
    QVERIFY2(b.ok(), b.errorText().c_str());
    QCOMPARE_STR(compareProgram(a.program, b.program, 0), std::string());
    QCOMPARE(moves(a.program).at(0)->target, Eigen::Vector3d(10.5, -2, 3));
    QCOMPARE_STR(firstError(c),
                 std::string("line 1, column 31: '\tG01   X10.50  Y-2.  F600. Z.3e1': unsupported word 'E'"));
    const GcodeParse d = parse("G01 X10.50 Y-2. F600. Z.3\r\n");
    QVERIFY2(d.ok(), d.errorText().c_str());
    QCOMPARE(moves(d.program).at(0)->target, Eigen::Vector3d(10.5, -2, 0.3));
}

void TstGcodeParser::relativeInchesAndOffsets() {
    const GcodeParse p =
        parse("G1 X10 Y10 Z10 F600\nG91\nG1 X1 Y-1\nG20 G1 Z1\nG21 G90\nG92 X0 Y0\nG1 X5\nG28\nG1 X1 Y1 Z1\n");
    QVERIFY2(p.ok(), p.errorText().c_str());
    const auto m = moves(p.program);
    QCOMPARE(m.size(), std::size_t(5));
    QCOMPARE(m[1]->target, Eigen::Vector3d(11, 9, 10));
    QCOMPARE(m[2]->target, Eigen::Vector3d(11, 9, 35.4));
    QCOMPARE(m[2]->feedMmPerS, 10.0); // F was given in mm/min before G20; unchanged
    // G92 X0 Y0 at (11, 9): program X5 is robot X 16.
    QCOMPARE(m[3]->target, Eigen::Vector3d(16, 9, 35.4));
    // G28 clears the offset.
    QCOMPARE(m[4]->target, Eigen::Vector3d(1, 1, 1));
    QCOMPARE(p.program.positionBefore(p.program.steps.size()), Eigen::Vector3d(1, 1, 1));
    const GcodeParse inch = parse("G20\nG1 X1 F10\n");
    QCOMPARE(moves(inch.program).at(0)->target.x(), 25.4);
    QCOMPARE(moves(inch.program).at(0)->feedMmPerS, 254.0 / 60.0);
}

void TstGcodeParser::homeDwellGripperPen() {
    const GcodeParse p =
        parse("G28\nG0 X10 Y0 Z20 F3000\nG1 Z5 F300\nG4 P250\nM280 P0 S100\nG4 S1.5\nG0 Z20\nM280 P0 S40\n");
    QVERIFY2(p.ok(), p.errorText().c_str());
    const auto& s = p.program.steps;
    QCOMPARE(s.size(), std::size_t(8));
    QCOMPARE(s[0].kind, StepKind::Home);
    QCOMPARE(s[1].kind, StepKind::Move);
    QCOMPARE(s[2].kind, StepKind::PenDown);
    QCOMPARE(s[3].kind, StepKind::Dwell);
    QCOMPARE(s[3].dwellS, 0.25);
    QCOMPARE(s[4].kind, StepKind::GripperClose);
    QCOMPARE(s[4].angleDeg, 100.0);
    QCOMPARE(s[5].dwellS, 1.5);
    QCOMPARE(s[6].kind, StepKind::PenUp);
    QVERIFY(s[6].rapid);
    QCOMPARE(s[7].kind, StepKind::GripperOpen);
    QCOMPARE(p.program.lengths().rapidMm, (Eigen::Vector3d(10, 0, 20) - Eigen::Vector3d(0, 0, 340)).norm() + 15.0);
    GcodeOptions noPen = testOptions();
    noPen.penMoves = false;
    const GcodeParse q = parse("G1 Z5 F300\n", noPen);
    QCOMPARE(q.program.steps.at(0).kind, StepKind::Move);
}

void TstGcodeParser::commentsAndLineNumbers() {
    const GcodeParse p = parse("; header\nG1 X1 F60 (go right) ; and more\n(only)\nN7 G1 X2\n");
    QVERIFY2(p.ok(), p.errorText().c_str());
    const auto& s = p.program.steps;
    QCOMPARE(s.size(), std::size_t(6));
    QCOMPARE(p.program.commentText(s[0]), std::string_view("header"));
    QCOMPARE(p.program.commentText(s[1]), std::string_view("go right"));
    QCOMPARE(p.program.commentText(s[2]), std::string_view("and more"));
    QCOMPARE(s[3].kind, StepKind::Move);
    QCOMPARE(s[3].line, 2u);
    QCOMPARE(p.program.commentText(s[4]), std::string_view("only"));
    QCOMPARE(s[5].line, 4u);
    GcodeOptions o = testOptions();
    o.keepComments = false;
    QCOMPARE(parse("; a\nG1 X1 F60 ; b\n", o).program.steps.size(), std::size_t(1));
}

void TstGcodeParser::checksumAccepted() {
    // N1 G1 X1 F60: XOR of its bytes.
    const std::string body = "N1 G1 X1 F60";
    unsigned x = 0;
    for (char c : body)
        x ^= static_cast<unsigned char>(c);
    const GcodeParse p = parse(body + "*" + std::to_string(x) + " ; trailing comment\n");
    QVERIFY2(p.ok(), p.errorText().c_str());
    QCOMPARE(moves(p.program).size(), std::size_t(1));
    const GcodeParse bad = parse(body + "*" + std::to_string(x ^ 1) + "\n");
    QCOMPARE_STR(firstError(bad), "line 1, column 13: '" + body + "*" + std::to_string(x ^ 1) +
                                      "': checksum mismatch: the line says *" + std::to_string(x ^ 1) +
                                      ", its bytes give *" + std::to_string(x));
    QVERIFY(bad.program.steps.empty());
}

void TstGcodeParser::lineNumberSequence() {
    GcodeOptions o = testOptions();
    o.checkLineNumbers = true;
    QVERIFY(parse("N1 G1 X1 F60\nN2 G1 X2\nN3 M110 N10\nN11 G1 X3\n", o).ok());
    const GcodeParse p = parse("N1 G1 X1 F60\nN3 G1 X2\n", o);
    QCOMPARE_STR(firstError(p),
                 std::string("line 2, column 1: 'N3 G1 X2': line number N3 out of sequence: expected N2"));
    QCOMPARE(moves(p.program).size(), std::size_t(1));
    QVERIFY(parse("N1 G1 X1 F60\nN3 G1 X2\n").ok()); // without the option N is only a label
}

void TstGcodeParser::endOfProgram() {
    const GcodeParse p = parse("G1 X1 F60\nM30\nG1 X2 this is not G-code\n");
    QVERIFY2(p.ok(), p.errorText().c_str());
    QCOMPARE(moves(p.program).size(), std::size_t(1));
}

void TstGcodeParser::errorLineChangesNothing() {
    // The bad line sets G91 and F before its bad word: neither may take effect.
    const GcodeParse p = parse("G1 X10 F600\nG91 G1 X1..2 F60\nG1 X20\n");
    QCOMPARE(p.errorCount, std::size_t(1));
    const auto m = moves(p.program);
    QCOMPARE(m.size(), std::size_t(2));
    QCOMPARE(m[1]->target.x(), 20.0);
    QCOMPARE(m[1]->feedMmPerS, 10.0);
    // A failing arc leaves no partial chords and keeps the mode.
    const GcodeParse a = parse("G1 X0 Y0 F600\nG2 X10 Y0 I3\nG1 X1\n");
    QCOMPARE(a.errorCount, std::size_t(1));
    QCOMPARE(moves(a.program).size(), std::size_t(2));
}

void TstGcodeParser::streamingMatchesWhole() {
    const std::string text =
        "; job\nG21 G90\nG28\nG0 X10 Y10 Z50 F3000\nG1 Z5 F300\nG2 X20 Y10 I5 J0 F600\nG3 X10 Y10 R5\n"
        "M280 P0 S100\nG4 P100\nG1 X1..2\nG0 Z50\nG1 X0 Y0";
    const GcodeParse whole = parse(text);
    for (std::size_t chunk : {std::size_t(1), std::size_t(2), std::size_t(7), std::size_t(64)}) {
        GcodeParser parser(testOptions());
        Program collected;
        collected.startMm = parser.program().startMm;
        for (std::size_t i = 0; i < text.size(); i += chunk) {
            parser.feed(std::string_view(text).substr(i, chunk));
            // Draining while parsing must lose nothing.
            Program part = parser.drain();
            for (Step s : part.steps) {
                if (s.kind == StepKind::Comment) {
                    collected.addComment(part.commentText(s), s.line);
                    continue;
                }
                collected.steps.push_back(s);
            }
        }
        parser.finish();
        Program rest = parser.drain();
        for (const Step& s : rest.steps)
            collected.steps.push_back(s);
        QCOMPARE_STR(compareProgram(whole.program, collected, 0), std::string());
        QCOMPARE(parser.errorCount(), whole.errorCount);
        QCOMPARE_STR(parser.errors().at(0).toString(), whole.errors.at(0).toString());
        QCOMPARE(parser.linesRead(), 12u);
    }
}

void TstGcodeParser::istreamChunks() {
    std::string text;
    for (int i = 0; i < 20000; ++i)
        text += "G1 X" + std::to_string(i % 100) + " Y" + std::to_string(i % 37) + " F1200\n";
    std::istringstream in(text);
    const GcodeParse p = parseGcode(in, testOptions());
    QVERIFY2(p.ok(), p.errorText().c_str());
    QCOMPARE(p.program.steps.size(), std::size_t(20000));
    QCOMPARE(p.program.steps.back().line, 20000u);
    QCOMPARE(p.program.steps.back().target, Eigen::Vector3d(99, 20000 % 37 == 0 ? 36 : (19999 % 37), 0));
}

void TstGcodeParser::longLineInChunks() {
    GcodeOptions o = testOptions();
    o.maxLineLength = 16;
    GcodeParser parser(o);
    parser.feed("G1 X1 F60\n; a comment that is far too lo");
    parser.feed("ng for the limit\nG1 X2\n");
    parser.finish();
    QCOMPARE(parser.errorCount(), std::size_t(1));
    QCOMPARE_STR(parser.errors().at(0).toString(),
                 std::string("line 2, column 17: '; a comment that ': line is longer than 16 characters"));
    QCOMPARE(parser.program().steps.size(), std::size_t(2));
    QCOMPARE(parser.program().steps.back().line, 3u);
}

void TstGcodeParser::fullLengthCommentWrittenBack() {
    // A comment that fills a line of the parser's limit is written back within that limit (as
    // ";text", not "; text", which is one byte too long), and reads back the same.
    GcodeOptions o;
    o.keepComments = true;
    const std::string text(o.maxLineLength - 1, 'c');
    const GcodeParse first = parseGcode(";" + text + "\nG28\n", o);
    QVERIFY2(first.ok(), first.errorText().c_str());
    const std::string written = toGcode(first.program);
    QVERIFY(written.find(";" + text + "\n") != std::string::npos);
    QVERIFY(written.find("; " + text) == std::string::npos);
    const GcodeParse again = parseGcode(written, o);
    QVERIFY2(again.ok(), again.errorText().c_str());
    QCOMPARE_STR(toGcode(again.program), written);
    // A shorter comment keeps the readable "; ".
    QVERIFY(toGcode(parseGcode("; short\n", o).program).find("; short\n") != std::string::npos);
}

void TstGcodeParser::arcsWithinTolerance_data() {
    QTest::addColumn<QString>("gcode");
    QTest::addColumn<double>("cx");
    QTest::addColumn<double>("cy");
    QTest::addColumn<double>("radius");
    QTest::addColumn<double>("sweepRad"); // signed: positive counter-clockwise
    QTest::addColumn<double>("tolerance");
    QTest::newRow("quarter cw") << "G2 X10 Y0 I0 J-10" << 0.0 << 0.0 << 10.0 << -std::numbers::pi / 2 << 0.01;
    QTest::newRow("quarter ccw") << "G3 X-10 Y20 I-10 J0" << -10.0 << 10.0 << 10.0 << std::numbers::pi / 2 << 0.01;
    QTest::newRow("full circle") << "G2 X0 Y10 I0 J-25" << 0.0 << -15.0 << 25.0 << -2 * std::numbers::pi << 0.005;
    QTest::newRow("half ccw coarse") << "G3 X0 Y-10 I0 J-10" << 0.0 << 0.0 << 10.0 << std::numbers::pi << 0.5;
    QTest::newRow("big fine") << "G2 X200 Y10 I100 J0" << 100.0 << 10.0 << 100.0 << -std::numbers::pi << 0.001;
}

void TstGcodeParser::arcsWithinTolerance() {
    QFETCH(QString, gcode);
    QFETCH(double, cx);
    QFETCH(double, cy);
    QFETCH(double, radius);
    QFETCH(double, sweepRad);
    QFETCH(double, tolerance);
    GcodeOptions o = testOptions();
    o.arcToleranceMm = tolerance;
    const GcodeParse p = parse("G1 X0 Y10 Z5 F600\n" + gcode.toStdString() + "\n", o);
    QVERIFY2(p.ok(), p.errorText().c_str());
    const auto m = moves(p.program);
    QVERIFY(m.size() >= 3);
    const Eigen::Vector2d c(cx, cy);
    double travelled = 0;
    Eigen::Vector2d prev = m[0]->target.head<2>();
    double prevAngle = std::atan2(prev.y() - cy, prev.x() - cx);
    for (std::size_t i = 1; i < m.size(); ++i) {
        const Eigen::Vector2d q = m[i]->target.head<2>();
        // Every chord end is on the circle, every chord midpoint within the tolerance of it.
        QVERIFY(std::abs((q - c).norm() - radius) < 1e-9);
        const double sagitta = radius - ((prev + q) / 2 - c).norm();
        QVERIFY2(sagitta <= tolerance + 1e-12, qPrintable(QString("sagitta %1").arg(sagitta)));
        const double a = std::atan2(q.y() - cy, q.x() - cx);
        double d = a - prevAngle;
        while (d > std::numbers::pi)
            d -= 2 * std::numbers::pi;
        while (d < -std::numbers::pi)
            d += 2 * std::numbers::pi;
        QVERIFY(sweepRad > 0 ? d > 0 : d < 0); // always the right way round
        travelled += d;
        prevAngle = a;
        prev = q;
        QCOMPARE(m[i]->line, 2u);
        QCOMPARE(m[i]->target.z(), 5.0);
    }
    QVERIFY(std::abs(travelled - sweepRad) < 1e-9);
    // Not wastefully many chords: one fewer would break the tolerance.
    const double n = static_cast<double>(m.size() - 1);
    const double sagittaFewer = radius * (1 - std::cos(std::abs(sweepRad) / (n - 1) / 2));
    QVERIFY(n == 1 || sagittaFewer > tolerance || std::abs(sweepRad) / n > std::numbers::pi / 2 - 1e-9);
}

// What the job check asks the parser after each line (core/program/job_check): was it an arc, and is the modal mode
// G91 now.
void TstGcodeParser::lastLineArcAndMode() {
    GcodeParser parser(testOptions());
    struct Case {
        const char* line;
        bool arc, relative;
    };
    const Case cases[] = {
        {"G1 X10 Y0 Z0 F600", false, false},
        {"G2 X0 Y10 I-10 J0", true, false}, // given
        {"X-10 Y0 I0 J-10", true, false},   // modal G2 with coordinates
        {"F300", false, false},
        {"; a comment", false, false},
        {"G3 F600", true, false}, // a G3 without geometry
        {"G91", false, true},
        {"G3 X1 Y1 R5", true, true}, // relative, and still
        {"G90 G1 X0 Y0", false, false},
        {"G2 X1..2", false, false},   // a line that does not scan
        {"G2 X5 Y0 P1", true, false}, // an arc refused for its words
        {"G91 G2 X10", true, false},  // a failed arc leaves the mode as it was
    };
    for (const Case& c : cases) {
        parser.feed(c.line);
        parser.feed("\n");
        QVERIFY2(parser.lastLineArc() == c.arc, c.line);
        QVERIFY2(parser.relative() == c.relative, c.line);
    }
}

void TstGcodeParser::arcByRadius() {
    // From (0, 0) to (10, 0): R5 is a half circle; G2 R+ goes over the top (centre (5, 0)).
    const GcodeParse cw = parse("G1 X0 Y0 F600\nG2 X10 Y0 R5\n");
    QVERIFY2(cw.ok(), cw.errorText().c_str());
    for (const Step* s : moves(cw.program))
        QVERIFY(s->target.y() >= -1e-9);
    // From (0, 0) to (10, 10) with R10: the short way (quarter) and the long way (three quarters).
    const GcodeParse shortArc = parse("G1 X0 Y0 F600\nG2 X10 Y10 R10\n");
    const GcodeParse longArc = parse("G1 X0 Y0 F600\nG2 X10 Y10 R-10\n");
    QVERIFY(shortArc.ok() && longArc.ok());
    const double shortLen = shortArc.program.lengths().feedMm, longLen = longArc.program.lengths().feedMm;
    QVERIFY(std::abs(shortLen - 10 * std::numbers::pi / 2) < 0.05);
    QVERIFY(std::abs(longLen - 10 * 3 * std::numbers::pi / 2) < 0.1);
    // Clockwise short arc from (0,0) to (10,10): centre (10, 0), passes above the chord's left.
    const auto m = moves(shortArc.program);
    for (std::size_t i = 1; i < m.size(); ++i)
        QVERIFY(std::abs((m[i]->target.head<2>() - Eigen::Vector2d(10, 0)).norm() - 10) < 1e-9);
    // Helix: Z runs linearly with the angle.
    const GcodeParse helix = parse("G1 X10 Y0 Z0 F600\nG3 X10 Y0 Z8 I-10 J0\n");
    const auto h = moves(helix.program);
    for (std::size_t i = 1; i < h.size(); ++i)
        QVERIFY(std::abs(h[i]->target.z() - 8.0 * static_cast<double>(i) / static_cast<double>(h.size() - 1)) < 1e-9);
}

void TstGcodeParser::errors_data() {
    QTest::addColumn<QString>("gcode");
    QTest::addColumn<QString>("message");
    auto row = [](const char* name, const char* g, const char* msg) {
        QTest::newRow(name) << QString(g) << QString(msg);
    };
    row("malformed number", "G1 X1..2", "line 1, column 5: 'G1 X1..2': malformed number");
    row("comma in number", "G1 X1,5 F60", "line 1, column 5: 'G1 X1,5 F60': malformed number");
    row("sign only", "G1 X- F60", "line 1, column 5: 'G1 X- F60': malformed number");
    row("missing number", "G1 X F60", "line 1, column 4: 'G1 X F60': 'X' needs a number");
    row("G without number", "G", "line 1, column 1: 'G': 'G' needs a number");
    row("bad command number", "G1.55 X1", "line 1, column 2: 'G1.55 X1': malformed command number");
    row("twice", "G1 X1 X2 F60", "line 1, column 7: 'G1 X1 X2 F60': 'X' appears twice");
    row("unsupported word", "G1 E5 F60", "line 1, column 4: 'G1 E5 F60': unsupported word 'E'");
    row("unsupported G", "G5 X1", "line 1, column 1: 'G5 X1': unsupported command G5");
    row("unsupported G.n", "G38.2 Z-10", "line 1, column 1: 'G38.2 Z-10': unsupported command G38.2");
    row("unsupported M", "M104 S200", "line 1, column 1: 'M104 S200': unsupported command M104");
    row("two commands", "G1 G4 P1", "line 1, column 4: 'G1 G4 P1': two commands on one line: 'G1' and 'G4'");
    row("open comment", "G1 X10 ( open", "line 1, column 8: 'G1 X10 ( open': comment '(' is not closed");
    row("unexpected character", "G1 X1 Y2 #", "line 1, column 10: 'G1 X1 Y2 #': unexpected character '#'");
    row("unexpected byte", "G1 X1\x01", "line 1, column 6: 'G1 X1\x01': unexpected byte 0x01");
    row("checksum without N", "G1 X1 F60*12", "line 1, column 10: 'G1 X1 F60*12': checksum without a line number (N)");
    row("checksum range", "N1 G1 X1*300",
        "line 1, column 10: 'N1 G1 X1*300': checksum after '*' must be a whole number 0..255");
    row("checksum empty", "N1 G1 X1*",
        "line 1, column 10: 'N1 G1 X1*': checksum after '*' must be a whole number 0..255");
    row("after checksum", "N1 G1 X1*12 G2", "line 1, column 13: 'N1 G1 X1*12 G2': text after the checksum");
    row("checksum mismatch", "N1 G28*0",
        "line 1, column 7: 'N1 G28*0': checksum mismatch: the line says *0, its bytes give *18");
    row("N not first", "G1 N5 X1", "line 1, column 4: 'G1 N5 X1': line number N must be the first word");
    row("N negative", "N-1 G28", "line 1, column 2: 'N-1 G28': line number N must be a whole number");
    row("N fraction", "N1.5 G28", "line 1, column 2: 'N1.5 G28': line number N must be a whole number");
    row("no motion", "X10 Y5", "line 1, column 1: 'X10 Y5': coordinates without a motion command (G0, G1, G2 or G3)");
    row("not a parameter", "G4 X5", "line 1, column 4: 'G4 X5': 'X' is not a parameter of G4");
    row("word without command", "F100 P5", "line 1, column 6: 'F100 P5': 'P' without a command");
    row("dwell needs time", "G4", "line 1, column 1: 'G4': G4 needs one of P (milliseconds) or S (seconds)");
    row("dwell both", "G4 P1 S1", "line 1, column 1: 'G4 P1 S1': G4 needs one of P (milliseconds) or S (seconds)");
    row("dwell negative", "G4 P-5", "line 1, column 4: 'G4 P-5': dwell time must not be negative");
    row("no feed", "G1 X5", "line 1, column 1: 'G1 X5': no feed rate: give F on or before the first G1");
    row("zero feed", "G1 X5 F0", "line 1, column 7: 'G1 X5 F0': feed rate F must be positive");
    row("G92 empty", "G92", "line 1, column 1: 'G92': G92 needs at least one of X, Y, Z");
    row("M280 missing", "M280 P0", "line 1, column 1: 'M280 P0': M280 needs P (servo) and S (angle)");
    row("M280 angle", "M280 P0 S200", "line 1, column 9: 'M280 P0 S200': servo angle S must lie in 0..180 degrees");
    row("M280 servo", "M280 P1.5 S90",
        "line 1, column 6: 'M280 P1.5 S90': servo index P must be a whole number 0..255");
    row("M110 needs N", "M110", "line 1, column 1: 'M110': M110 needs N (the line number)");
    row("M110 N huge", "M110 N99999999999",
        "line 1, column 6: 'M110 N99999999999': M110 line number N must be a whole number 0..2147483646");
    row("M110 N fraction", "M110 N2.5",
        "line 1, column 6: 'M110 N2.5': M110 line number N must be a whole number 0..2147483646");
    row("arc no centre", "G1 X0 Y0 F60\nG2 X10 Y0",
        "line 2, column 1: 'G2 X10 Y0': arc needs I and J (centre offset) or R (radius)");
    row("arc I and R", "G1 X0 Y0 F60\nG2 X10 Y0 I5 R5",
        "line 2, column 14: 'G2 X10 Y0 I5 R5': arc needs I/J or R, not both");
    row("arc off circle", "G1 X0 Y0 F60\nG2 X10 Y0 I3",
        "line 2, column 11: 'G2 X10 Y0 I3': arc end is not on the circle: radius 3 mm at the start, 7 mm at the end");
    row("arc zero radius", "G1 X0 Y0 F60\nG2 X0 Y0 I0 J0", "line 2, column 10: 'G2 X0 Y0 I0 J0': arc radius is zero");
    row("arc R too small", "G1 X0 Y0 F60\nG2 X10 Y0 R2",
        "line 2, column 11: 'G2 X10 Y0 R2': arc radius 2 mm is too small for the chord of 10 mm");
    row("arc R same points", "G1 X0 Y0 F60\nG2 X0 Y0 R5",
        "line 2, column 10: 'G2 X0 Y0 R5': an arc given by R needs distinct start and end points");
    row("arc R zero", "G1 X0 Y0 F60\nG2 X5 Y0 R0", "line 2, column 10: 'G2 X5 Y0 R0': arc radius R must not be zero");
    row("arc no feed", "G2 X5 Y0 R5",
        "line 1, column 1: 'G2 X5 Y0 R5': no feed rate: give F on or before the first G2/G3");
    row("second line", "G28\nG0 X1 Y1 Z1 Q2", "line 2, column 13: 'G0 X1 Y1 Z1 Q2': unsupported word 'Q'");
}

void TstGcodeParser::errors() {
    QFETCH(QString, gcode);
    QFETCH(QString, message);
    const GcodeParse p = parse(gcode.toStdString() + "\n");
    QCOMPARE(p.errorCount, std::size_t(1));
    QCOMPARE(QString::fromStdString(firstError(p)), message);
    // The bad line added nothing: only the good first line's move (if any) is there.
    for (const Step& s : p.program.steps)
        QVERIFY(s.line != p.errors.front().line);
}

void TstGcodeParser::errorLimit() {
    GcodeOptions o = testOptions();
    o.maxErrors = 3;
    std::string text;
    for (int i = 0; i < 10; ++i)
        text += "G1 X1..2\n";
    const GcodeParse p = parse(text, o);
    QCOMPARE(p.errorCount, std::size_t(10));
    QCOMPARE(p.errors.size(), std::size_t(3));
    QCOMPARE(p.errors[2].line, 3u);
    QVERIFY(p.errorText("job.gcode").find("job.gcode: line 1, column 5") == 0);
    QVERIFY(p.errorText().find("7 more errors") != std::string::npos);
    const GcodeParse missing = parseGcodeFile("/nonexistent/job.gcode");
    QCOMPARE(missing.errors.at(0).reason, std::string("cannot open /nonexistent/job.gcode"));
}

QTEST_GUILESS_MAIN(TstGcodeParser)
#include "tst_gcode_parser.moc"
