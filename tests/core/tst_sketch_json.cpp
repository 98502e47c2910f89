// Tests of the sketch and pick-and-place JSON documents: round trips through files, and exact errors for bad documents.
#include "core/program/generator.h"
#include "core/program/sketch.h"

#include <QTemporaryDir>
#include <QtTest>

#include <numbers>

using namespace delta;

#define QCOMPARE_STR(actual, expected) QCOMPARE(QString::fromStdString(actual), QString::fromStdString(expected))

class TstSketchJson : public QObject {
    Q_OBJECT
private slots:
    void sketchRoundTrip();
    void sketchErrors_data();
    void sketchErrors();
    void pickPlaceRoundTrip();
    void pickPlaceErrors_data();
    void pickPlaceErrors();
};

void TstSketchJson::sketchRoundTrip() {
    Sketch s;
    s.name = "all shapes";
    s.drawing.penDownZMm = 3;
    s.drawing.penUpZMm = 13.5;
    s.drawing.optimiseTravel = false;
    s.shapes = {SketchPolyline{{{0, 0}, {1, 2}, {3, -4.25}}, true}, SketchLine{{1, 1}, {2, 2}},
                SketchRect{{-5, -5}, 10, 20}, SketchCircle{{7, 8}, 9},
                SketchArc{{1, 2}, 3, std::numbers::pi / 2, -std::numbers::pi}};
    QTemporaryDir dir;
    const std::string path = dir.filePath("s.sketch.json").toStdString();
    QCOMPARE_STR(saveSketchFile(s, path), std::string());
    const SketchLoad back = loadSketchFile(path);
    QVERIFY2(back.sketch, formatErrors(back.errors).c_str());
    QCOMPARE_STR(sketchToJson(*back.sketch), sketchToJson(s));
    QVERIFY(back.sketch->drawing == s.drawing);
    const auto& arc = std::get<SketchArc>(back.sketch->shapes[4]);
    QVERIFY(std::abs(arc.sweepRad + std::numbers::pi) < 1e-12);
    // Same strokes from both.
    const auto a = flatten(s, 0.01), b = flatten(*back.sketch, 0.01);
    QCOMPARE(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i)
        QCOMPARE(a[i].size(), b[i].size());
    QCOMPARE(loadSketchFile("/nonexistent.json").errors.at(0).toString(),
             std::string("/nonexistent.json: cannot open"));
}

void TstSketchJson::sketchErrors_data() {
    QTest::addColumn<QString>("json");
    QTest::addColumn<QString>("message");
    const QString head = R"({"format": "deltastudio-sketch", "version": 1, )";
    QTest::newRow("syntax") << "{"
                            << "s.json:1:2: invalid JSON: ";
    QTest::newRow("format") << R"({"format": "svg", "version": 1, "shapes": []})"
                            << "s.json: format: is 'svg', expected 'deltastudio-sketch'";
    QTest::newRow("version") << R"({"format": "deltastudio-sketch", "version": 2, "shapes": []})"
                             << "s.json: version: 2 is not a version this program reads (1..1)";
    QTest::newRow("unknown key") << head + R"("shapes": [], "colour": 1})"
                                 << "s.json: colour: unknown key";
    QTest::newRow("shapes missing") << head + R"("name": "x"})"
                                    << "s.json: shapes: must be an array";
    QTest::newRow("type") << head + R"("shapes": [{"type": "star"}]})"
                          << "s.json: shapes[0].type: 'star' is not one of polyline, line, rect, circle, arc";
    QTest::newRow("radius") << head + R"("shapes": [{"type": "circle", "centreMm": [0, 0], "radiusMm": -2}]})"
                            << "s.json: shapes[0].radiusMm: must be positive";
    QTest::newRow("point") << head + R"("shapes": [{"type": "line", "fromMm": [0], "toMm": [1, 1]}]})"
                           << "s.json: shapes[0].fromMm: must be an array of 2 numbers";
    QTest::newRow("points") << head + R"("shapes": [{"type": "polyline", "pointsMm": [[0, 0], [1, "a"]]}]})"
                            << "s.json: shapes[0].pointsMm[1]: must be an array of 2 numbers";
    QTest::newRow("one point") << head + R"("shapes": [{"type": "polyline", "pointsMm": [[0, 0]]}]})"
                               << "s.json: shapes[0].pointsMm: needs at least 2 points";
    QTest::newRow("shape key")
        << head + R"("shapes": [{"type": "rect", "cornerMm": [0, 0], "widthMm": 1, "heightMm": 1, "r": 2}]})"
        << "s.json: shapes[0].r: unknown key";
    QTest::newRow("sweep")
        << head + R"("shapes": [{"type": "arc", "centreMm": [0, 0], "radiusMm": 1, "startDeg": 0, "sweepDeg": 400}]})"
        << "s.json: shapes[0].sweepDeg: must be non-zero and at most 360 in magnitude";
    QTest::newRow("pen") << head + R"("drawing": {"penDownZMm": 5, "penUpZMm": 5}, "shapes": []})"
                         << "s.json: drawing.penUpZMm: must be above penDownZMm";
    QTest::newRow("feed type") << head + R"("drawing": {"drawFeedMmPerS": "fast"}, "shapes": []})"
                               << "s.json: drawing.drawFeedMmPerS: must be a number";
}

void TstSketchJson::sketchErrors() {
    QFETCH(QString, json);
    QFETCH(QString, message);
    const SketchLoad r = sketchFromJson(json.toStdString(), "s.json");
    QVERIFY(!r.sketch);
    QVERIFY(!r.errors.empty());
    QVERIFY2(QString::fromStdString(r.errors[0].toString()).startsWith(message), r.errors[0].toString().c_str());
}

void TstSketchJson::pickPlaceRoundTrip() {
    PickPlaceJob job;
    job.name = "two";
    job.options.gripAngleDeg = 120;
    job.options.servo = 2;
    job.items = {{{1, 2, 3}, {4, 5, 6}, "a"}, {{-1, -2, 3}, {0, 0, 26}, ""}};
    const PickPlaceLoad back = pickPlaceFromJson(pickPlaceToJson(job));
    QVERIFY2(back.job, formatErrors(back.errors).c_str());
    QVERIFY(back.job->options == job.options);
    QCOMPARE(back.job->items.size(), std::size_t(2));
    QCOMPARE(back.job->items[1].placeMm, Eigen::Vector3d(0, 0, 26));
    QCOMPARE_STR(back.job->items[0].label, std::string("a"));
    QCOMPARE_STR(pickPlaceToJson(*back.job), pickPlaceToJson(job));
}

void TstSketchJson::pickPlaceErrors_data() {
    QTest::addColumn<QString>("json");
    QTest::addColumn<QString>("message");
    const QString head = R"({"format": "deltastudio-pick-place", "version": 1, )";
    QTest::newRow("items") << head + R"("items": 3})"
                           << "p.json: items: must be an array";
    QTest::newRow("pick") << head + R"("items": [{"pickMm": [0, 0], "placeMm": [0, 0, 0]}]})"
                          << "p.json: items[0].pickMm: must be an array of 3 numbers";
    QTest::newRow("place missing") << head + R"("items": [{"pickMm": [0, 0, 0]}]})"
                                   << "p.json: items[0].placeMm: missing";
    QTest::newRow("angle") << head + R"("options": {"gripAngleDeg": 190}, "items": []})"
                           << "p.json: options.gripAngleDeg: must lie in 0..180 degrees";
    QTest::newRow("servo") << head + R"("options": {"servo": 1.5}, "items": []})"
                           << "p.json: options.servo: must be a whole number 0..255";
    QTest::newRow("approach") << head + R"("options": {"approachHeightMm": 0}, "items": []})"
                              << "p.json: options.approachHeightMm: must be positive";
    QTest::newRow("option key") << head + R"("options": {"speed": 1}, "items": []})"
                                << "p.json: options.speed: unknown key";
}

void TstSketchJson::pickPlaceErrors() {
    QFETCH(QString, json);
    QFETCH(QString, message);
    const PickPlaceLoad r = pickPlaceFromJson(json.toStdString(), "p.json");
    QVERIFY(!r.job);
    QVERIFY(!r.errors.empty());
    QCOMPARE(QString::fromStdString(r.errors[0].toString()), message);
}

QTEST_GUILESS_MAIN(TstSketchJson)
#include "tst_sketch_json.moc"
