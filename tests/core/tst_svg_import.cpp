// Tests of SVG import: units and viewBox, path commands (absolute and relative), curves within tolerance, transforms,
// errors.
#include "core/program/svg_import.h"

#include <QtTest>

#include <cmath>
#include <numbers>

using namespace delta;

#define QCOMPARE_STR(actual, expected) QCOMPARE(QString::fromStdString(actual), QString::fromStdString(expected))

namespace {

SvgImportOptions unitMm() {
    SvgImportOptions o;
    o.mmPerUnit = 1.0;
    return o;
}

std::vector<SketchPolyline> lines(const std::string& body, SvgImportOptions o = unitMm()) {
    const SvgImport r = importSvg("<svg xmlns=\"http://www.w3.org/2000/svg\">" + body + "</svg>", o);
    if (!r.sketch)
        qWarning("%s", r.errors.empty() ? "?" : r.errors[0].toString().c_str());
    std::vector<SketchPolyline> out;
    if (r.sketch)
        for (const SketchShape& s : r.sketch->shapes)
            out.push_back(std::get<SketchPolyline>(s));
    return out;
}

bool samePoints(const SketchPolyline& a, const SketchPolyline& b) {
    if (a.points.size() != b.points.size() || a.closed != b.closed)
        return false;
    for (std::size_t i = 0; i < a.points.size(); ++i)
        if ((a.points[i] - b.points[i]).norm() > 1e-9)
            return false;
    return true;
}

Eigen::Vector2d cubicAt(const Eigen::Vector2d* p, double t) {
    const double u = 1 - t;
    return u * u * u * p[0] + 3 * u * u * t * p[1] + 3 * u * t * t * p[2] + t * t * t * p[3];
}

} // namespace

class TstSvgImport : public QObject {
    Q_OBJECT
private slots:
    void viewBoxAndUnits();
    void absoluteAndRelativePaths();
    void cubicWithinTolerance();
    void quadraticAndSmooth();
    void ellipticalArc();
    void transforms();
    void basicShapes();
    void skippedContent();
    void errors_data();
    void errors();
};

void TstSvgImport::viewBoxAndUnits() {
    // 100 mm wide for 200 user units: half a millimetre per unit; Y flipped onto the bed.
    const SvgImport r = importSvg("<?xml version=\"1.0\"?>\n<!-- made elsewhere -->\n<svg width=\"100mm\" "
                                  "height=\"50mm\" viewBox=\"0 0 200 100\">"
                                  "<rect x=\"10\" y=\"10\" width=\"20\" height=\"10\"/></svg>");
    QVERIFY(r.sketch);
    const auto& p = std::get<SketchPolyline>(r.sketch->shapes.at(0));
    QVERIFY(p.closed);
    QCOMPARE(p.points.size(), std::size_t(4));
    QVERIFY((p.points[0] - Eigen::Vector2d(5, -5)).norm() < 1e-12);
    QVERIFY((p.points[2] - Eigen::Vector2d(15, -10)).norm() < 1e-12);
    // No size at all: CSS pixels, 96 per inch.
    const SvgImport px = importSvg("<svg><line x1=\"0\" y1=\"0\" x2=\"96\" y2=\"0\"/></svg>");
    QVERIFY(std::abs(std::get<SketchPolyline>(px.sketch->shapes.at(0)).points[1].x() - 25.4) < 1e-12);
    // Centred and offset.
    SvgImportOptions o = unitMm();
    o.centre = true;
    o.offsetMm = {1, 2};
    const auto c = lines("<line x1=\"10\" y1=\"10\" x2=\"30\" y2=\"10\"/>", o);
    QVERIFY((c.at(0).points[0] - Eigen::Vector2d(-9, 2)).norm() < 1e-12);
    QVERIFY((c.at(0).points[1] - Eigen::Vector2d(11, 2)).norm() < 1e-12);
}

void TstSvgImport::absoluteAndRelativePaths() {
    const auto a = lines("<path d=\"M10 10 L20 10 L20 20 Z M30 30 L40 40\"/>");
    const auto b = lines("<path d=\"m10 10 l10 0 0 10 z m20 20 l10 10\"/>");
    const auto c = lines("<path d=\"M10,10H20V20z M30,30 40,40\"/>");
    const auto d = lines("<path d=\"M10 10h10v10Z m20,20 10,10\"/>");
    QCOMPARE(a.size(), std::size_t(2));
    QVERIFY(a[0].closed && !a[1].closed);
    QCOMPARE(a[0].points.size(), std::size_t(3));
    for (const auto* other : {&b, &c, &d}) {
        QCOMPARE(other->size(), std::size_t(2));
        QVERIFY(samePoints(a[0], (*other)[0]));
        QVERIFY(samePoints(a[1], (*other)[1]));
    }
    QVERIFY((a[1].points[1] - Eigen::Vector2d(40, -40)).norm() < 1e-12);
}

void TstSvgImport::cubicWithinTolerance() {
    for (double tol : {0.5, 0.05, 0.005}) {
        SvgImportOptions o = unitMm();
        o.toleranceMm = tol;
        o.flipY = false;
        const auto l = lines("<path d=\"M0 0 C0 40 60 40 60 0\"/>", o);
        QCOMPARE(l.size(), std::size_t(1));
        const Eigen::Vector2d ctrl[4] = {{0, 0}, {0, 40}, {60, 40}, {60, 0}};
        const auto& pts = l[0].points;
        QVERIFY((pts.front() - ctrl[0]).norm() < 1e-12 && (pts.back() - ctrl[3]).norm() < 1e-12);
        // Every point of the curve is within the tolerance of the polyline.
        for (int k = 0; k <= 2000; ++k) {
            const Eigen::Vector2d q = cubicAt(ctrl, k / 2000.0);
            double best = 1e9;
            for (std::size_t i = 1; i < pts.size(); ++i) {
                const Eigen::Vector2d ab = pts[i] - pts[i - 1];
                const double t = std::clamp((q - pts[i - 1]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
                best = std::min(best, (pts[i - 1] + t * ab - q).norm());
            }
            QVERIFY2(best <= tol + 1e-9, qPrintable(QString("distance %1 at t %2").arg(best).arg(k / 2000.0)));
        }
        qInfo("tolerance %.3f mm: %zu points", tol, pts.size());
    }
}

void TstSvgImport::quadraticAndSmooth() {
    SvgImportOptions o = unitMm();
    o.flipY = false;
    // Q then T mirrors the control point: a symmetric wave through (20, 0) and (40, 0).
    const auto l = lines("<path d=\"M0 0 Q10 20 20 0 T40 0\"/>", o);
    QCOMPARE(l.size(), std::size_t(1));
    double maxY = -1e9, minY = 1e9;
    for (const auto& p : l[0].points) {
        maxY = std::max(maxY, p.y());
        minY = std::min(minY, p.y());
    }
    QVERIFY(std::abs(maxY - 10) < 0.06 && std::abs(minY + 10) < 0.06); // a quadratic peaks at half its control height
    // S after C reflects the second control point: same as writing it out.
    const auto s = lines("<path d=\"M0 0 C0 10 10 10 10 0 S20 -10 20 0\"/>", o);
    const auto c = lines("<path d=\"M0 0 C0 10 10 10 10 0 C10 -10 20 -10 20 0\"/>", o);
    QVERIFY(samePoints(s.at(0), c.at(0)));
}

void TstSvgImport::ellipticalArc() {
    // From (0, 0) to (20, 0), radius 10, sweep 1: the upper half on screen (SVG y < 0), so y > 0 on the bed.
    for (const char* d : {"M0 0 A10 10 0 0 1 20 0", "M0 0a10 10 0 0120 0", "M0,0 a 10,10 0 1,1 20,0"}) {
        const auto l = lines(std::string("<path d=\"") + d + "\"/>");
        QCOMPARE(l.size(), std::size_t(1));
        for (const auto& p : l[0].points) {
            QVERIFY(std::abs((p - Eigen::Vector2d(10, 0)).norm() - 10) < 1e-9);
            QVERIFY(p.y() >= -1e-9);
        }
        QVERIFY((l[0].points.back() - Eigen::Vector2d(20, 0)).norm() < 1e-12);
    }
    // Radii too small are scaled up (F.6.6): still a half circle through both ends.
    const auto up = lines("<path d=\"M0 0 A1 1 0 0 0 20 0\"/>");
    for (const auto& p : up.at(0).points)
        QVERIFY(std::abs((p - Eigen::Vector2d(10, 0)).norm() - 10) < 1e-9 && p.y() <= 1e-9);
    // A rotated ellipse: large arc, x-axis rotation 30°.
    const auto rot = lines("<path d=\"M0 0 A20 10 30 1 0 15 5\"/>");
    QVERIFY((rot.at(0).points.back() - Eigen::Vector2d(15, -5)).norm() < 1e-12);
}

void TstSvgImport::transforms() {
    const auto t = lines("<g transform=\"translate(10 20) scale(2)\"><line x1=\"0\" y1=\"0\" x2=\"5\" y2=\"0\"/></g>");
    QVERIFY((t.at(0).points[0] - Eigen::Vector2d(10, -20)).norm() < 1e-12);
    QVERIFY((t.at(0).points[1] - Eigen::Vector2d(20, -20)).norm() < 1e-12);
    // Nested groups compose outer × inner; rotate about a point; matrix.
    const auto n = lines("<g transform=\"translate(100,0)\"><g transform=\"rotate(90)\">"
                         "<line x1=\"0\" y1=\"0\" x2=\"10\" y2=\"0\"/></g></g>"
                         "<line transform=\"rotate(180 5 5)\" x1=\"0\" y1=\"0\" x2=\"10\" y2=\"0\"/>"
                         "<polyline transform=\"matrix(1 0 0 1 5 6)\" points=\"0,0 1,1\"/>");
    QCOMPARE(n.size(), std::size_t(3));
    QVERIFY((n[0].points[1] - Eigen::Vector2d(100, -10)).norm() < 1e-12);
    QVERIFY((n[1].points[0] - Eigen::Vector2d(10, -10)).norm() < 1e-12);
    QVERIFY((n[1].points[1] - Eigen::Vector2d(0, -10)).norm() < 1e-12);
    QVERIFY((n[2].points[1] - Eigen::Vector2d(6, -7)).norm() < 1e-12);
    // A circle under a non-uniform scale keeps the tolerance in millimetres.
    SvgImportOptions o = unitMm();
    o.flipY = false;
    o.toleranceMm = 0.01;
    const auto e = lines("<circle transform=\"scale(10 1)\" cx=\"0\" cy=\"0\" r=\"5\"/>", o);
    const auto& pts = e.at(0).points;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const Eigen::Vector2d mid = (pts[i] + pts[(i + 1) % pts.size()]) / 2;
        const double onEllipse = std::hypot(mid.x() / 50, mid.y() / 5);
        QVERIFY(onEllipse <= 1 + 1e-12 && (1 - onEllipse) * 5 <= 0.011); // inside, and close
    }
}

void TstSvgImport::basicShapes() {
    const auto s = lines("<polygon points=\"0,0 10,0 10,10\"/><polyline points=\"0 0 5 5 10 0\"/>"
                         "<ellipse cx=\"0\" cy=\"0\" rx=\"20\" ry=\"10\"/><circle cx=\"5\" cy=\"5\" r=\"3\"/>");
    QCOMPARE(s.size(), std::size_t(4));
    QVERIFY(s[0].closed && !s[1].closed && s[2].closed && s[3].closed);
    QCOMPARE(s[0].points.size(), std::size_t(3));
    for (const auto& p : s[2].points)
        QVERIFY(std::abs(std::hypot(p.x() / 20, p.y() / 10) - 1) < 1e-12);
    for (const auto& p : s[3].points)
        QVERIFY(std::abs((p - Eigen::Vector2d(5, -5)).norm() - 3) < 1e-12);
}

void TstSvgImport::skippedContent() {
    const SvgImport r = importSvg("<!DOCTYPE svg [ <!ENTITY x \"y\"> ]><svg><defs><path d=\"M0 0 L1 1\"/></defs>"
                                  "<![CDATA[ <not> ]]><text x=\"1\">hi &amp; bye</text>"
                                  "<g style=\"display: none\"><line x1=\"0\" y1=\"0\" x2=\"1\" y2=\"1\"/></g>"
                                  "<rect x=\"0\" y=\"0\" width=\"5\" height=\"5\" rx=\"1\"/></svg>",
                                  unitMm(), "s.svg");
    QVERIFY(r.sketch);
    QCOMPARE(r.sketch->shapes.size(), std::size_t(1));
    QCOMPARE(r.warnings.size(), std::size_t(2));
    QCOMPARE_STR(r.warnings[0], std::string("s.svg: <text> is not imported"));
    QCOMPARE_STR(r.warnings[1], std::string("s.svg: <rect> rounded corners (rx, ry) are drawn square"));
    QCOMPARE_STR(r.sketch->name, std::string("s.svg"));
}

void TstSvgImport::errors_data() {
    QTest::addColumn<QString>("svg");
    QTest::addColumn<QString>("message");
    auto row = [](const char* n, const char* s, const char* m) { QTest::newRow(n) << QString(s) << QString(m); };
    row("no svg", "<html/>", "t.svg:1: the root element is <html>, not <svg>");
    row("empty", "   ", "t.svg:1: no <svg> element");
    row("path number", "<svg>\n<path d=\"M0 0 L10\"/></svg>",
        "t.svg:2: <path> d: expected a number for L at '' (character 9)");
    row("path start", "<svg><path d=\"L10 10\"/></svg>",
        "t.svg:1: <path> d: a path must start with M at '10 10' (character 2)");
    row("path command", "<svg><path d=\"M0 0 B1 1\"/></svg>",
        "t.svg:1: <path> d: unknown command 'B' at 'B1 1' (character 6)");
    row("arc flag", "<svg><path d=\"M0 0 A5 5 0 2 0 10 0\"/></svg>",
        "t.svg:1: <path> d: expected an arc flag (0 or 1) at '2 0 10 0' (character 13)");
    row("points", "<svg><polyline points=\"0,0 1\"/></svg>",
        "t.svg:1: <polyline> points: expected a pair of numbers at '' (character 6)");
    row("radius", "<svg><circle cx=\"0\" cy=\"0\" r=\"-1\"/></svg>", "t.svg:1: <circle> r must be positive");
    row("missing", "<svg><rect x=\"0\" y=\"0\" width=\"5\"/></svg>", "t.svg:1: <rect> height: missing");
    row("unit", "<svg><circle cx=\"1mm\" cy=\"0\" r=\"1\"/></svg>",
        "t.svg:1: <circle> cx: unit 'mm' is not supported here (use user units)");
    row("transform", "<svg><g transform=\"spin(5)\"></g></svg>",
        "t.svg:1: <g> transform: spin with 1 numbers is not a transform");
    row("mismatch", "<svg><g>\n</svg>", "t.svg:2: </svg> closes <g>");
    row("unclosed", "<svg><g></g>", "t.svg:1: <svg> is not closed at the end of the file");
    row("unquoted", "<svg width=100></svg>", "t.svg:1: <svg> attribute 'width': value must be quoted");
    row("comment", "<svg><!-- x </svg>", "t.svg:1: comment is not closed");
    row("viewBox", "<svg viewBox=\"0 0 10\"></svg>",
        "t.svg:1: <svg> viewBox: expected four numbers, width and height positive");
}

void TstSvgImport::errors() {
    QFETCH(QString, svg);
    QFETCH(QString, message);
    const SvgImport r = importSvg(svg.toStdString(), unitMm(), "t.svg");
    QVERIFY(!r.sketch);
    QCOMPARE(QString::fromStdString(r.errors.empty() ? "<no error>" : r.errors[0].toString()), message);
}

QTEST_GUILESS_MAIN(TstSvgImport)
#include "tst_svg_import.moc"
