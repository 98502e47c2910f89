// Tests of the program generators: drawing (pen lifts, travel optimisation), pick-and-place, and generate → G-code →
// parse round trips.
#include "core/program/gcode_parser.h"
#include "core/program/gcode_writer.h"
#include "core/program/generator.h"
#include "core/program/travel_order.h"

#include <QtTest>

#include <algorithm>
#include <numbers>
#include <random>

using namespace delta;

#define QCOMPARE_STR(actual, expected) QCOMPARE(QString::fromStdString(actual), QString::fromStdString(expected))

namespace {

const Eigen::Vector3d kHome(0, 0, 340);

Sketch squareWithDiagonals() {
    Sketch s;
    s.name = "square";
    s.shapes.push_back(SketchRect{{-30, -30}, 60, 60});
    s.shapes.push_back(SketchLine{{-30, -30}, {30, 30}});
    s.shapes.push_back(SketchLine{{-30, 30}, {30, -30}});
    s.shapes.push_back(SketchCircle{{0, 0}, 20});
    s.shapes.push_back(SketchArc{{0, 0}, 10, 0, std::numbers::pi});
    return s;
}

Sketch randomLines(unsigned seed, int count) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-50, 50);
    Sketch s;
    s.name = "random";
    for (int i = 0; i < count; ++i) {
        const Eigen::Vector2d a(u(rng), u(rng));
        std::uniform_real_distribution<double> d(-5, 5);
        s.shapes.push_back(SketchLine{a, a + Eigen::Vector2d(d(rng), d(rng))});
    }
    return s;
}

// Pen-up XY travel the program really does: the XY length of its rapid moves.
double rapidXyTravel(const Program& p) {
    double total = 0;
    Eigen::Vector3d at = p.startMm;
    for (const Step& s : p.steps) {
        if (s.kind == StepKind::Home)
            at = p.homeMm;
        if (!s.isMove())
            continue;
        if (s.rapid)
            total += (s.target - at).head<2>().norm();
        at = s.target;
    }
    return total;
}

GcodeOptions parseOptions(bool penMoves) {
    GcodeOptions o;
    o.startMm = kHome;
    o.homeMm = kHome;
    o.penMoves = penMoves;
    return o;
}

double bruteForceTravel(const Eigen::Vector2d& start, const std::vector<StrokeEnds>& ends) {
    const std::size_t n = ends.size();
    std::vector<std::size_t> perm(n);
    for (std::size_t i = 0; i < n; ++i)
        perm[i] = i;
    double best = std::numeric_limits<double>::infinity();
    do {
        for (unsigned mask = 0; mask < (1u << n); ++mask) {
            TravelPlan p;
            p.order = perm;
            for (std::size_t i = 0; i < n; ++i)
                p.reversed.push_back((mask >> i) & 1u);
            best = std::min(best, travelLengthMm(start, ends, p));
        }
    } while (std::next_permutation(perm.begin(), perm.end()));
    return best;
}

} // namespace

class TstGenerator : public QObject {
    Q_OBJECT
private slots:
    void drawingStructure();
    void drawingRoundTrip();
    void drawingRoundTripFramed();
    void flattenTolerance();
    void shapesFromTwoPointsAndMoved();
    void travelOptimisationReducesTravel();
    void closedStrokesStartAnywhere();
    void twoOptNearOptimalOnSmallSets();
    void joinedStrokesKeepPenDown();
    void pickPlaceStructure();
    void pickPlaceRoundTrip();
};

void TstGenerator::drawingStructure() {
    Sketch s = squareWithDiagonals();
    s.drawing.penDownZMm = 2;
    s.drawing.penUpZMm = 12;
    const DrawingProgram d = generateDrawing(s, kHome, kHome);
    const Program& p = d.program;
    QCOMPARE(d.travel.strokes, std::size_t(5));
    QCOMPARE(p.steps.at(2).kind, StepKind::Home);
    int downs = 0, ups = 0;
    bool penDown = false;
    for (const Step& st : p.steps) {
        if (st.kind == StepKind::PenDown) {
            QVERIFY(!penDown);
            QCOMPARE(st.target.z(), 2.0);
            QCOMPARE(st.feedMmPerS, s.drawing.penFeedMmPerS);
            penDown = true;
            ++downs;
        } else if (st.kind == StepKind::PenUp) {
            QVERIFY(penDown);
            QCOMPARE(st.target.z(), 12.0);
            penDown = false;
            ++ups;
        } else if (st.kind == StepKind::Move) {
            // Drawing with the pen down, travel with it up; never a rapid on the paper.
            QCOMPARE(st.rapid, !penDown);
            QCOMPARE(st.target.z(), penDown ? 2.0 : 12.0);
            QCOMPARE(st.feedMmPerS, penDown ? s.drawing.drawFeedMmPerS : s.drawing.travelFeedMmPerS);
        }
    }
    QVERIFY(!penDown);
    // Five strokes; a stroke that starts where the last one ended keeps the pen down.
    QVERIFY(downs >= 3 && downs <= 5);
    QCOMPARE(ups, downs);
    QCOMPARE(d.travel.penLifts, std::size_t(downs));
    QVERIFY(d.travel.twoOptMm <= d.travel.nearestNeighbourMm + 1e-9);
    QVERIFY(d.travel.optimisedMm <= d.travel.twoOptMm + 1e-9);
    QVERIFY(std::abs(rapidXyTravel(p) - d.travel.optimisedMm) < 1e-9);
}

void TstGenerator::closedStrokesStartAnywhere() {
    // A row of squares whose given starting corners are the far ones: starting each at the
    // corner nearest the travel path shortens it, and every square is still drawn whole.
    Sketch s;
    for (int i = 0; i < 6; ++i)
        s.shapes.push_back(
            SketchPolyline{{{i * 30.0 + 10, 10}, {i * 30.0 + 10, 0}, {i * 30.0, 0}, {i * 30.0, 10}}, true});
    const Eigen::Vector3d start(-20, 0, 50);
    s.drawing.homeFirst = false;
    const DrawingProgram d = generateDrawing(s, start, start);
    qInfo("squares: travel %.1f mm given, %.1f after 2-opt, %.1f with seams", d.travel.givenOrderMm, d.travel.twoOptMm,
          d.travel.optimisedMm);
    QVERIFY(d.travel.optimisedMm < d.travel.twoOptMm - 10);
    QVERIFY(std::abs(rapidXyTravel(d.program) - d.travel.optimisedMm) < 1e-9);
    QVERIFY(std::abs(d.program.lengths().feedMm - 6 * 40.0 - 6 * (s.drawing.penUpZMm - s.drawing.penDownZMm)) < 1e-9);
}

void TstGenerator::drawingRoundTrip() {
    const DrawingProgram d = generateDrawing(squareWithDiagonals(), kHome, kHome);
    const std::string gcode = toGcode(d.program);
    const GcodeParse parsed = parseGcode(gcode, parseOptions(true));
    QVERIFY2(parsed.ok(), parsed.errorText().c_str());
    QCOMPARE_STR(compareProgram(d.program, parsed.program, 5e-4), std::string());
    // And once more: G-code of the parsed program is the same text.
    QCOMPARE_STR(toGcode(parsed.program), gcode);
    // Source lines map back: the step on line n is what line n of the text says.
    std::vector<std::string> lines;
    std::istringstream in(gcode);
    for (std::string l; std::getline(in, l);)
        lines.push_back(l);
    for (const Step& s : parsed.program.steps) {
        QVERIFY(s.line >= 1 && s.line <= lines.size());
        if (s.kind == StepKind::PenDown)
            QVERIFY(lines[s.line - 1].rfind("G1 Z", 0) == 0);
    }
}

void TstGenerator::drawingRoundTripFramed() {
    const DrawingProgram d = generateDrawing(squareWithDiagonals(), kHome, kHome);
    GcodeWriteOptions w;
    w.lineNumbers = true;
    const std::string gcode = toGcode(d.program, w);
    QVERIFY(gcode.find("N1 G21*") == 0);
    GcodeOptions o = parseOptions(true);
    o.checkLineNumbers = true;
    const GcodeParse parsed = parseGcode(gcode, o);
    QVERIFY2(parsed.ok(), parsed.errorText().c_str());
    QCOMPARE_STR(compareProgram(d.program, parsed.program, 5e-4), std::string());
}

void TstGenerator::shapesFromTwoPointsAndMoved() {
    // A rectangle from any two opposite corners has its lower-left one as corner.
    const SketchRect r = rectThrough({20, 10}, {-10, -5});
    QCOMPARE(r.corner, Eigen::Vector2d(-10, -5));
    QCOMPARE(r.widthMm, 30.0);
    QCOMPARE(r.heightMm, 15.0);
    const SketchCircle c = circleThrough({1, 2}, {4, 6});
    QCOMPARE(c.centre, Eigen::Vector2d(1, 2));
    QCOMPARE(c.radiusMm, 5.0);
    // Moving a shape moves every stroke point by the same amount.
    const Eigen::Vector2d d(3, -7);
    const std::vector<SketchShape> shapes = {SketchPolyline{{{0, 0}, {1, 2}, {3, -4}}, true},
                                             SketchLine{{1, 1}, {2, 2}}, r, c,
                                             SketchArc{{1, 2}, 3, 0.5, -std::numbers::pi}};
    for (SketchShape shape : shapes) {
        const Stroke before = flatten(shape, 0.01);
        translate(shape, d);
        const Stroke after = flatten(shape, 0.01);
        QCOMPARE(after.size(), before.size());
        for (std::size_t i = 0; i < after.size(); ++i)
            QVERIFY((after[i] - before[i] - d).norm() < 1e-12);
    }
    // One shape's stroke is what flattening the sketch gives, a one-point polyline included.
    QCOMPARE(flatten(SketchShape(SketchPolyline{{{4, 5}}, false}), 0.01).size(), std::size_t(1));
}

void TstGenerator::flattenTolerance() {
    Sketch s;
    s.shapes.push_back(SketchCircle{{5, -3}, 40});
    for (double tol : {0.5, 0.05, 0.001}) {
        const std::vector<Stroke> strokes = flatten(s, tol);
        QCOMPARE(strokes.size(), std::size_t(1));
        const Stroke& c = strokes[0];
        QCOMPARE(c.front(), c.back());
        for (std::size_t i = 1; i < c.size(); ++i) {
            QVERIFY(std::abs((c[i] - Eigen::Vector2d(5, -3)).norm() - 40) < 1e-9);
            const double sagitta = 40 - ((c[i] + c[i - 1]) / 2 - Eigen::Vector2d(5, -3)).norm();
            QVERIFY(sagitta <= tol + 1e-12);
        }
        QCOMPARE(static_cast<int>(c.size()) - 1, arcSegments(40, 2 * std::numbers::pi, tol));
    }
    QCOMPARE(arcSegments(10, std::numbers::pi, 100), 2); // never more than a quarter turn per chord
}

void TstGenerator::travelOptimisationReducesTravel() {
    for (unsigned seed : {1u, 2u, 3u}) {
        Sketch s = randomLines(seed, 150);
        const DrawingProgram d = generateDrawing(s, kHome, kHome);
        qInfo("seed %u: travel %.1f mm in the given order, %.1f after nearest neighbour, %.1f after 2-opt", seed,
              d.travel.givenOrderMm, d.travel.nearestNeighbourMm, d.travel.optimisedMm);
        QVERIFY(d.travel.nearestNeighbourMm < 0.5 * d.travel.givenOrderMm);
        QVERIFY(d.travel.optimisedMm < d.travel.nearestNeighbourMm);
        QVERIFY(std::abs(rapidXyTravel(d.program) - d.travel.optimisedMm) < 1e-6);
        // Every stroke is still drawn, in one direction or the other.
        s.drawing.optimiseTravel = false;
        const DrawingProgram plain = generateDrawing(s, kHome, kHome);
        QCOMPARE(plain.travel.optimisedMm, plain.travel.givenOrderMm);
        QVERIFY(std::abs(plain.program.lengths().feedMm - d.program.lengths().feedMm) < 1e-6);
    }
}

void TstGenerator::twoOptNearOptimalOnSmallSets() {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-50, 50);
    int strictlyBetterThanGreedy = 0, reachedOptimum = 0;
    double worst = 1;
    for (int trial = 0; trial < 30; ++trial) {
        std::vector<StrokeEnds> ends;
        for (int i = 0; i < 5; ++i) {
            const Eigen::Vector2d a(u(rng), u(rng));
            ends.push_back({a, a + Eigen::Vector2d(u(rng), u(rng)) / 5}); // short strokes, as drawings have
        }
        const Eigen::Vector2d start(u(rng), u(rng));
        TravelPlan plan = nearestNeighbourPlan(start, ends);
        const double greedy = travelLengthMm(start, ends, plan);
        improveTwoOpt(start, ends, plan);
        const double opt = travelLengthMm(start, ends, plan);
        const double best = bruteForceTravel(start, ends);
        QVERIFY(opt <= greedy + 1e-9);
        QVERIFY(opt >= best - 1e-9);
        strictlyBetterThanGreedy += opt < greedy - 1e-9;
        reachedOptimum += opt <= best + 1e-9;
        worst = std::max(worst, opt / best);
        std::vector<std::size_t> sorted = plan.order;
        std::sort(sorted.begin(), sorted.end());
        for (std::size_t i = 0; i < sorted.size(); ++i)
            QCOMPARE(sorted[i], i);
    }
    qInfo("2-opt: better than greedy in %d of 30, optimal in %d, worst %.3f x optimum", strictlyBetterThanGreedy,
          reachedOptimum, worst);
    QVERIFY(strictlyBetterThanGreedy > 0);
    QVERIFY(reachedOptimum >= 15);
}

void TstGenerator::joinedStrokesKeepPenDown() {
    Sketch s;
    s.shapes.push_back(SketchLine{{0, 0}, {10, 0}});
    s.shapes.push_back(SketchLine{{10, 0}, {10, 10}});
    s.drawing.optimiseTravel = false;
    const DrawingProgram d = generateDrawing(s, kHome, kHome);
    QCOMPARE(d.travel.penLifts, std::size_t(1));
    QCOMPARE(std::count_if(d.program.steps.begin(), d.program.steps.end(),
                           [](const Step& st) { return st.kind == StepKind::PenDown; }),
             std::ptrdiff_t(1));
}

void TstGenerator::pickPlaceStructure() {
    PickPlaceJob job;
    job.items = {{{40, 0, 10}, {0, 0, 10}, "first"}, {{-40, 0, 10}, {0, 0, 30}, ""}};
    job.options.dwellS = 0.25;
    const Program p = generatePickPlace(job, kHome, kHome);
    std::vector<StepKind> kinds;
    for (const Step& s : p.steps)
        if (s.kind != StepKind::Comment)
            kinds.push_back(s.kind);
    using K = StepKind;
    const std::vector<K> perItem = {K::Move, K::Move, K::GripperClose, K::Dwell, K::Move,
                                    K::Move, K::Move, K::GripperOpen,  K::Dwell, K::Move};
    std::vector<K> expected = {K::Home, K::GripperOpen, K::Dwell};
    for (int i = 0; i < 2; ++i)
        expected.insert(expected.end(), perItem.begin(), perItem.end());
    QVERIFY(kinds == expected);
    int grips = 0;
    for (std::size_t i = 0; i < p.steps.size(); ++i) {
        const Step& s = p.steps[i];
        if (s.kind == K::GripperClose) {
            QCOMPARE(s.angleDeg, job.options.gripAngleDeg);
            // Closing happens at the pick point, reached by a straight vertical approach.
            const Eigen::Vector3d at = p.positionBefore(i);
            QCOMPARE(at, job.items[static_cast<std::size_t>(grips)].pickMm);
            QCOMPARE(p.steps[i - 1].kind, K::Comment);
            QVERIFY(p.commentText(p.steps[i - 1]).find("commandType 2") != std::string_view::npos);
            ++grips;
        }
        if (s.kind == K::Dwell)
            QCOMPARE(s.dwellS, 0.25);
    }
    QCOMPARE(grips, 2);
    QVERIFY(p.commentText(p.steps[5]).find("first: pick at (40, 0, 10)") == 0);
}

void TstGenerator::pickPlaceRoundTrip() {
    PickPlaceJob job;
    job.items = {{{40, 0, 10}, {0, 0, 10}, ""}, {{-20, 35, 10}, {0, 0, 30}, ""}, {{-20, -35, 10}, {0, 0, 50}, ""}};
    const Program p = generatePickPlace(job, kHome, kHome);
    const std::string gcode = toGcode(p);
    QVERIFY(gcode.find("M280 P0 S100") != std::string::npos);
    QVERIFY(gcode.find("M280 P0 S40") != std::string::npos);
    const GcodeParse parsed = parseGcode(gcode, parseOptions(false));
    QVERIFY2(parsed.ok(), parsed.errorText().c_str());
    QCOMPARE_STR(compareProgram(p, parsed.program, 5e-4), std::string());
}

QTEST_GUILESS_MAIN(TstGenerator)
#include "tst_generator.moc"
