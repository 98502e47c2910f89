// Contour error (core/analysis/contour_error.h) on synthetic traces with closed-form answers: an exact square,
// the square 0.3 mm off, corners rounded, cut and overshot by known amounts, G0 travel kept out of the drawing
// figures, the windowed search against an all-pairs search, and bad input.
#include "core/analysis/contour_error.h"
#include "core/program/gcode_parser.h"

#include <QtTest>

#include <cmath>
#include <random>
#include <string>
#include <vector>

using delta::contourError;
using delta::ContourReport;
using delta::ContourResult;
using delta::Program;
using delta::TraceSample;
using Eigen::Vector3d;

class TstContourError : public QObject {
    Q_OBJECT
private slots:
    void exactSquareIsZero();
    void squareLiftedByPointThree();
    void squareOffsetOutwardByPointThree();
    void roundedCornerGivesTheArcsFigures();
    void cutCornerIsMissedWithItsLine();
    void overshootPastACorner();
    void travelIsNotDrawing();
    void windowEqualsAllPairs();
    void badInputIsAPreciseError();
};

namespace {

// A 20 mm square drawn from the origin, lines 2..5 (line 1 is a comment); no pen moves.
const char* kSquare = "; square\nG1 X20 Y0 F50\nG1 X20 Y20\nG1 X0 Y20\nG1 X0 Y0\n";

Program parse(const std::string& text) {
    delta::GcodeOptions o;
    o.startMm = Vector3d(0, 0, 0);
    delta::GcodeParse p = delta::parseGcode(text, o);
    if (!p.ok())
        qFatal("%s", p.errorText().c_str());
    return p.program;
}

// Points along a polyline every `step` mm or less, every vertex included exactly.
std::vector<Vector3d> along(const std::vector<Vector3d>& vertices, double step = 0.05) {
    std::vector<Vector3d> out{vertices.front()};
    for (std::size_t i = 1; i < vertices.size(); ++i) {
        const Vector3d a = vertices[i - 1], b = vertices[i];
        const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
        for (int k = 1; k <= n; ++k)
            out.push_back(a + (b - a) * (static_cast<double>(k) / n));
    }
    return out;
}

// A quarter arc from angle a0 to a1 [rad] around `c`, `n` + 1 points (n even: the middle included).
std::vector<Vector3d> arc(const Vector3d& c, double r, double a0, double a1, int n = 2000) {
    std::vector<Vector3d> out;
    for (int k = 0; k <= n; ++k) {
        const double a = a0 + (a1 - a0) * k / n;
        out.push_back(c + r * Vector3d(std::cos(a), std::sin(a), 0));
    }
    return out;
}

std::vector<TraceSample> timed(const std::vector<Vector3d>& points, double t0S = 2.0, double dtS = 0.001) {
    std::vector<TraceSample> out;
    for (std::size_t i = 0; i < points.size(); ++i)
        out.push_back({t0S + dtS * static_cast<double>(i), points[i]});
    return out;
}

ContourReport run(const Program& p, const std::vector<TraceSample>& t, const delta::ContourOptions& o = {}) {
    ContourResult r = contourError(p, t, o);
    if (!r.ok())
        qFatal("unexpected error: %s", r.error.toString().c_str());
    return *r.report;
}

void append(std::vector<Vector3d>& to, const std::vector<Vector3d>& more) {
    to.insert(to.end(), more.begin(), more.end());
}

} // namespace

void TstContourError::exactSquareIsZero() {
    const auto trace = timed(along({{0, 0, 0}, {20, 0, 0}, {20, 20, 0}, {0, 20, 0}, {0, 0, 0}}));
    const ContourReport r = run(parse(kSquare), trace);
    QCOMPARE(r.samples.size(), trace.size());
    QVERIFY(r.all.maxMm < 1e-12);
    QVERIFY(r.drawing.has_value());
    QCOMPARE(r.drawing->samples, trace.size());
    QVERIFY(r.drawing->maxMm < 1e-12 && r.drawing->rmsMm < 1e-12 && r.drawing->p95Mm < 1e-12);
    QCOMPARE(r.corners.size(), std::size_t(3)); // the turns after lines 2, 3, 4; the loop's close is its end
    QCOMPARE(r.corners[0].line, 2u);
    QCOMPARE(r.corners[0].turnDeg, 90.0);
    QVERIFY(r.maxOvershootMm.has_value() && *r.maxOvershootMm < 1e-12);
    for (const auto& c : r.corners)
        QVERIFY(c.closestMm.has_value() && *c.closestMm < 1e-12);
    QVERIFY(r.missed.empty());
    QCOMPARE(r.jobS, 0.001 * static_cast<double>(trace.size() - 1));
    QCOMPARE(r.relocations, std::size_t(1)); // the first sample only
}

void TstContourError::squareLiftedByPointThree() {
    const auto trace = timed(along({{0, 0, 0.3}, {20, 0, 0.3}, {20, 20, 0.3}, {0, 20, 0.3}, {0, 0, 0.3}}));
    const ContourReport r = run(parse(kSquare), trace);
    QVERIFY(std::abs(r.drawing->rmsMm - 0.3) < 1e-12);
    QVERIFY(std::abs(r.drawing->p95Mm - 0.3) < 1e-12);
    QVERIFY(std::abs(r.drawing->maxMm - 0.3) < 1e-12);
    // Every commanded point (the start and the four ends) was missed by 0.3 mm > the 0.1 mm tolerance.
    QCOMPARE(r.missed.size(), std::size_t(5));
    QCOMPARE(r.missed[0].line, 2u);
    QCOMPARE(r.missed[4].line, 5u);
    for (const auto& m : r.missed)
        QVERIFY(m.closestMm.has_value() && std::abs(*m.closestMm - 0.3) < 1e-12);
    // Above the corner, not outside it: no overshoot.
    QVERIFY(*r.maxOvershootMm < 1e-12);
}

void TstContourError::squareOffsetOutwardByPointThree() {
    // The outward offset curve: the sides 0.3 mm out, each corner an arc of radius 0.3 around it.
    const double d = 0.3, pi = std::acos(-1.0);
    std::vector<Vector3d> pts = along({{0, -d, 0}, {20, -d, 0}});
    append(pts, arc({20, 0, 0}, d, -pi / 2, 0));
    append(pts, along({{20 + d, 0, 0}, {20 + d, 20, 0}}));
    append(pts, arc({20, 20, 0}, d, 0, pi / 2));
    append(pts, along({{20, 20 + d, 0}, {0, 20 + d, 0}}));
    append(pts, arc({0, 20, 0}, d, pi / 2, pi));
    append(pts, along({{-d, 20, 0}, {-d, 0, 0}}));
    const ContourReport r = run(parse(kSquare), timed(pts));
    QVERIFY(std::abs(r.drawing->maxMm - d) < 1e-9);
    QVERIFY(std::abs(r.drawing->rmsMm - d) < 1e-9);
    QVERIFY(std::abs(r.drawing->p95Mm - d) < 1e-9);
    QCOMPARE(r.corners.size(), std::size_t(3));
    for (const auto& c : r.corners) {
        QVERIFY2(std::abs(c.overshootMm - d) < 1e-9, std::to_string(c.overshootMm).c_str());
        QVERIFY(std::abs(*c.closestMm - d) < 1e-9);
    }
    QVERIFY(std::abs(*r.maxOvershootMm - d) < 1e-9);
}

void TstContourError::roundedCornerGivesTheArcsFigures() {
    // The corner at (20, 0) (the end of line 2) rounded by a tangent arc of radius 1: the arc's middle is
    // r (1 − 1/√2) from both sides and r (√2 − 1) from the corner, on the inner side (no overshoot).
    const double r0 = 1.0, pi = std::acos(-1.0);
    std::vector<Vector3d> pts = along({{0, 0, 0}, {20 - r0, 0, 0}});
    append(pts, arc({20 - r0, r0, 0}, r0, -pi / 2, 0, 40));
    append(pts, along({{20, r0, 0}, {20, 20, 0}, {0, 20, 0}, {0, 0, 0}}));
    const ContourReport r = run(parse(kSquare), timed(pts));
    QVERIFY(std::abs(r.drawing->maxMm - r0 * (1 - 1 / std::sqrt(2.0))) < 1e-9);
    QVERIFY(std::abs(*r.corners[0].closestMm - r0 * (std::sqrt(2.0) - 1)) < 1e-9);
    QVERIFY(r.corners[0].overshootMm < 1e-12);
    QVERIFY(*r.corners[1].closestMm < 1e-12);
    QCOMPARE(r.missed.size(), std::size_t(1));
    QCOMPARE(r.missed[0].line, 2u);
    QVERIFY((r.missed[0].atMm - Vector3d(20, 0, 0)).norm() < 1e-12);
    QVERIFY(!r.worst.empty());
    QVERIFY(r.worst[0].line == 2u || r.worst[0].line == 3u);
    QVERIFY(std::abs(r.worst[0].distanceMm - r.drawing->maxMm) < 1e-12);
    // The p95 of a trace that is on the path for more than 95 % of its samples is 0.
    QVERIFY(r.drawing->p95Mm < 1e-12);
}

void TstContourError::cutCornerIsMissedWithItsLine() {
    // The corner at (20, 20) (the end of line 3) cut by a straight chord from (20, 19) to (19, 20), its middle
    // sampled: the corner is √2/2 mm from it.
    const auto trace =
        timed(along({{0, 0, 0}, {20, 0, 0}, {20, 19, 0}, {19.5, 19.5, 0}, {19, 20, 0}, {0, 20, 0}, {0, 0, 0}}));
    const ContourReport r = run(parse(kSquare), trace);
    QCOMPARE(r.missed.size(), std::size_t(1));
    QCOMPARE(r.missed[0].line, 3u);
    QVERIFY(std::abs(*r.missed[0].closestMm - std::sqrt(0.5)) < 1e-9);
    QVERIFY(std::abs(r.drawing->maxMm - 0.5) < 1e-9); // the chord's middle (19.5, 19.5) is 0.5 from both sides
}

void TstContourError::overshootPastACorner() {
    // Past the corner at (20, 0) by 0.2 mm, then back onto the next side at (20, 1).
    const auto trace = timed(along({{0, 0, 0}, {20.2, 0, 0}, {20, 1, 0}, {20, 20, 0}, {0, 20, 0}, {0, 0, 0}}));
    const ContourReport r = run(parse(kSquare), trace);
    QVERIFY(std::abs(r.corners[0].overshootMm - 0.2) < 1e-12);
    QVERIFY(r.corners[1].overshootMm < 1e-12);
    QVERIFY(std::abs(*r.maxOvershootMm - 0.2) < 1e-12);
    QVERIFY(std::abs(r.drawing->maxMm - 0.2) < 1e-12);
    QVERIFY(r.missed.empty()); // it went through the corner on its way past
}

void TstContourError::travelIsNotDrawing() {
    // After the square a G0 to (−30, −30) (line 6), traced 1 mm off at its middle, then a drawn line (7).
    const Program p = parse(std::string(kSquare) + "G0 X-30 Y-30\nG1 X-40 Y-30\n");
    const Vector3d mid = Vector3d(-15, -15, 0) + Vector3d(1, -1, 0).normalized();
    const auto trace =
        timed(along({{0, 0, 0}, {20, 0, 0}, {20, 20, 0}, {0, 20, 0}, {0, 0, 0}, mid, {-30, -30, 0}, {-40, -30, 0}}));
    const ContourReport r = run(p, trace);
    QVERIFY(std::abs(r.all.maxMm - 1.0) < 1e-12);
    QVERIFY(r.drawing->maxMm < 1e-12);
    QVERIFY(r.drawing->samples < r.all.samples);
    QCOMPARE(r.worst[0].line, 6u);
    QVERIFY(std::abs(r.worst[0].distanceMm - 1.0) < 1e-12);
    QVERIFY(r.missed.empty()); // the travel's end is no drawing point, but it was reached anyway
}

void TstContourError::windowEqualsAllPairs() {
    // A 2000-segment zigzag traced with noise, and once skipping a fifth of it (a jump: the search relocates).
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> noise(-0.2, 0.2);
    std::string g;
    std::vector<Vector3d> vertices{{0, 0, 0}};
    for (int i = 1; i <= 2000; ++i) {
        const Vector3d v(0.5 * i, (i % 2) ? 3.0 : 0.0, 0);
        vertices.push_back(v);
        g += "G1 X" + std::to_string(v.x()) + " Y" + std::to_string(v.y()) + " F50\n";
    }
    const Program p = parse(g);
    for (const bool jump : {false, true}) {
        std::vector<Vector3d> pts;
        for (const Vector3d& v : along(vertices, 0.3))
            if (!jump || v.x() < 200 || v.x() > 400)
                pts.push_back(v + Vector3d(noise(rng), noise(rng), noise(rng)));
        const ContourReport r = run(p, timed(pts));
        double worstGap = 0;
        for (std::size_t i = 0; i < pts.size(); ++i) {
            double best = 1e300;
            for (std::size_t j = 1; j < vertices.size(); ++j) {
                const Vector3d a = vertices[j - 1], d = vertices[j] - a;
                const double t = std::clamp((pts[i] - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
                best = std::min(best, (a + t * d - pts[i]).norm());
            }
            worstGap = std::max(worstGap, std::abs(r.samples[i].distanceMm - best));
        }
        QVERIFY2(worstGap < 1e-12, std::to_string(worstGap).c_str());
        QVERIFY(jump ? r.relocations >= 2 : r.relocations == 1);
    }
}

void TstContourError::badInputIsAPreciseError() {
    const Program square = parse(kSquare);
    ContourResult r = contourError(square, {});
    QVERIFY(!r.ok());
    QCOMPARE(r.error.field, std::string("trace"));
    QCOMPARE(r.error.why, std::string("the trace has no samples"));

    r = contourError(parse("; nothing but a comment\n"), timed({{0, 0, 0}}));
    QVERIFY(!r.ok());
    QCOMPARE(r.error.field, std::string("program"));
    QVERIFY(r.error.why.find("no move") != std::string::npos);

    auto trace = timed({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}});
    trace[3].tS = trace[2].tS;
    r = contourError(square, trace);
    QVERIFY(!r.ok());
    QCOMPARE(r.error.field, std::string("trace[3].t_s"));

    trace = timed({{0, 0, 0}, {1, 0, 0}});
    trace[1].posMm.y() = std::nan("");
    r = contourError(square, trace);
    QVERIFY(!r.ok());
    QCOMPARE(r.error.field, std::string("trace[1].pos_mm"));

    delta::ContourOptions o;
    o.windowSegments = 0;
    r = contourError(square, timed({{0, 0, 0}}), o);
    QVERIFY(!r.ok());
    QCOMPARE(r.error.field, std::string("options"));
}

QTEST_APPLESS_MAIN(TstContourError)
#include "tst_contour_error.moc"
