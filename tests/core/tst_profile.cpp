// Tests of the robot profile: the default file, JSON round trips, and every load and validation message (exact text).
#include "core/profile/robot_profile.h"

#include <QTemporaryDir>
#include <QtTest>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>

using namespace delta;
using Json = nlohmann::ordered_json;

namespace {

constexpr double kDeg = 3.141592653589793 / 180.0;

struct ValidationCase {
    const char* name;
    std::function<void(RobotProfile&)> change;
    const char* expected; // every error's toString(), one a line
};

RobotProfile withWrist() {
    RobotProfile p = RobotProfile::thesisPrototype();
    p.wrist = WristProfile{};
    return p;
}

const std::vector<ValidationCase>& validationCases() {
    static const std::vector<ValidationCase> cases = {
        {"name empty", [](RobotProfile& p) { p.name.clear(); }, "name: must not be empty"},
        {"minZ infinite", [](RobotProfile& p) { p.minZMm = std::numeric_limits<double>::infinity(); },
         "minZMm: must be a finite number"},
        {"singularity margin 90", [](RobotProfile& p) { p.singularityMarginRad = 90 * kDeg; },
         "singularityMarginDeg: singularity margin must lie in [0°, 90°), got 90°"},
        {"singularity margin negative", [](RobotProfile& p) { p.singularityMarginRad = -2 * kDeg; },
         "singularityMarginDeg: singularity margin must lie in [0°, 90°), got -2°"},
        {"height NaN", [](RobotProfile& p) { p.columns[0].heightMm = std::nan(""); },
         "columns.A.heightMm: must be a finite number"},
        {"height negative", [](RobotProfile& p) { p.columns[0].heightMm = -5; },
         "columns.A.heightMm: height must be positive, got -5 mm"},
        {"link zero", [](RobotProfile& p) { p.columns[2].linkMm = 0; },
         "columns.C.linkMm: link length must be positive, got 0 mm"},
        {"counts zero", [](RobotProfile& p) { p.columns[1].countsPerMm = 0; },
         "columns.B.countsPerMm: encoder ratio must be positive, got 0 counts per mm"},
        {"direction 2", [](RobotProfile& p) { p.columns[0].direction = 2; },
         "columns.A.direction: direction must be +1 or -1, got 2"},
        {"min drop negative", [](RobotProfile& p) { p.columns[1].minDropMm = -3; },
         "columns.B.minDropMm: minimum drop must not be negative (above the top platform), got -3 mm"},
        {"travel empty",
         [](RobotProfile& p) {
             p.columns[2].minDropMm = 100;
             p.columns[2].maxDropMm = 50;
         },
         "columns.C.maxDropMm: runner travel is empty: maximum drop 50 mm is not greater than minimum drop 100 mm"},
        {"travel below bed", [](RobotProfile& p) { p.columns[0].maxDropMm = 600; },
         "columns.A.maxDropMm: maximum drop 600 mm goes below the bed (column height 520 mm)"},
        {"min tilt negative", [](RobotProfile& p) { p.columns[0].minTiltRad = -1 * kDeg; },
         "columns.A.minTiltDeg: minimum tilt must not be negative, got -1°"},
        {"max tilt 95", [](RobotProfile& p) { p.columns[0].maxTiltRad = 95 * kDeg; },
         "columns.A.maxTiltDeg: maximum tilt must not exceed 90°, got 95°"},
        {"tilt range empty",
         [](RobotProfile& p) {
             p.columns[1].minTiltRad = 80 * kDeg;
             p.columns[1].maxTiltRad = 75 * kDeg;
         },
         "columns.B.maxTiltDeg: tilt range is empty: minimum 80° is not below maximum 75°"},
        {"link cannot reach centre",
         [](RobotProfile& p) {
             p.columns[2].axisXMm = -231;
             p.columns[2].axisYMm = 0;
             p.columns[2].linkMm = 200;
         },
         "columns.C.linkMm: link length 200 mm cannot reach the workspace centre, 231 mm away"},
        {"link cannot reach centre (offset)",
         [](RobotProfile& p) {
             p.columns[2].linkMm = 150;
             p.columns[2].effectorOffsetXMm = 10;
         },
         "columns.C.linkMm: link length 150 mm cannot reach the workspace centre, 164.3 mm away"},
        {"collinear columns",
         [](RobotProfile& p) {
             p.columns[1].axisXMm = 0;
             p.columns[2].axisXMm = 0;
             p.columns[2].axisYMm = 20;
         },
         "the column axes (less the effector offsets) lie on one line: the drops do not fix the effector position"},
        {"centre out of travel",
         [](RobotProfile& p) {
             p.columns[0].maxDropMm = 50;
             p.columns[2].minDropMm = 200;
         },
         "the workspace centre cannot be reached at any height: the runner travel and the bed leave Z from 295.6 mm "
         "to 140.9 mm"},
        {"centre tilt outside joint", [](RobotProfile& p) { p.columns[0].minTiltRad = 45 * kDeg; },
         "columns.A: at the workspace centre the link is tilted 40.7° from vertical, outside the allowed 45° to 75°"},
        {"wrist a1 zero",
         [](RobotProfile& p) {
             p = withWrist();
             p.wrist->a1Mm = 0;
         },
         "wrist.a1Mm: a1 must be positive, got 0 mm"},
        {"wrist a2 negative",
         [](RobotProfile& p) {
             p = withWrist();
             p.wrist->a2Mm = -1;
         },
         "wrist.a2Mm: a2 must be positive, got -1 mm"},
        {"wrist a1 NaN",
         [](RobotProfile& p) {
             p = withWrist();
             p.wrist->a1Mm = std::nan("");
         },
         "wrist.a1Mm: must be a finite number"},
        {"wrist theta3 empty",
         [](RobotProfile& p) {
             p = withWrist();
             p.wrist->theta3MinRad = 10 * kDeg;
             p.wrist->theta3MaxRad = 5 * kDeg;
         },
         "wrist.theta3MaxDeg: θ3 range is empty: minimum 10° is not below maximum 5°"},
        {"wrist theta4 empty",
         [](RobotProfile& p) {
             p = withWrist();
             p.wrist->theta4MinRad = 0;
             p.wrist->theta4MaxRad = 0;
         },
         "wrist.theta4MaxDeg: θ4 range is empty: minimum 0° is not below maximum 0°"},
        {"two errors",
         [](RobotProfile& p) {
             p.columns[0].heightMm = -5;
             p.columns[1].linkMm = 0;
         },
         "columns.A.heightMm: height must be positive, got -5 mm\ncolumns.B.linkMm: link length must be positive, got "
         "0 "
         "mm"},
    };
    return cases;
}

struct LoadCase {
    const char* name;
    std::function<std::string()> text;
    const char* expected;
};

Json prototypeJson() {
    return Json::parse(profileToJson(RobotProfile::thesisPrototype()));
}

std::function<std::string()> edited(std::function<void(Json&)> edit) {
    return [edit] {
        Json j = prototypeJson();
        edit(j);
        return j.dump(2);
    };
}

const std::vector<LoadCase>& loadCases() {
    static const std::vector<LoadCase> cases = {
        {"syntax error", [] { return std::string("{\n  \"schemaVersion\": 1,\n  \"name\" \"x\"\n}\n"); },
         "robot.json:3:12: invalid JSON: syntax error while parsing object separator - unexpected string literal; "
         "expected ':'"},
        {"truncated", [] { return std::string("{\n  \"schemaVersion\": 1,\n"); },
         "robot.json:3:1: invalid JSON: syntax error while parsing object key - unexpected end of input; expected "
         "string "
         "literal"},
        {"not an object", [] { return std::string("[1, 2]"); },
         "robot.json: the profile must be a JSON object, got an array"},
        {"no schemaVersion", edited([](Json& j) { j.erase("schemaVersion"); }), "robot.json: schemaVersion: missing"},
        {"schemaVersion 2", edited([](Json& j) { j["schemaVersion"] = 2; }),
         "robot.json: schemaVersion: 2 is not supported (this build reads version 1)"},
        {"schemaVersion string", edited([](Json& j) { j["schemaVersion"] = "1"; }),
         "robot.json: schemaVersion: \"1\" is not supported (this build reads version 1)"},
        {"missing link", edited([](Json& j) { j["columns"]["C"].erase("linkMm"); }),
         "robot.json: columns.C.linkMm: missing"},
        {"height string", edited([](Json& j) { j["columns"]["B"]["heightMm"] = "520"; }),
         "robot.json: columns.B.heightMm: must be a number, got a string"},
        {"tilt null", edited([](Json& j) { j["columns"]["A"]["maxTiltDeg"] = nullptr; }),
         "robot.json: columns.A.maxTiltDeg: must be a number, got null"},
        {"direction fraction", edited([](Json& j) { j["columns"]["A"]["direction"] = 1.5; }),
         "robot.json: columns.A.direction: must be an integer, got 1.5"},
        {"unknown column field", edited([](Json& j) { j["columns"]["A"]["linkMM"] = 230; }),
         "robot.json: columns.A.linkMM: unknown key"},
        {"missing column", edited([](Json& j) { j["columns"].erase("C"); }), "robot.json: columns.C: missing"},
        {"column not an object", edited([](Json& j) { j["columns"]["B"] = 3; }),
         "robot.json: columns.B: must be an object, got a number"},
        {"extra column", edited([](Json& j) { j["columns"]["D"] = Json::object(); }),
         "robot.json: columns.D: unknown key"},
        {"columns an array", edited([](Json& j) { j["columns"] = Json::array(); }),
         "robot.json: columns: must be an object, got an array"},
        {"missing wrist", edited([](Json& j) { j.erase("wrist"); }), "robot.json: wrist: missing"},
        {"wrist a number", edited([](Json& j) { j["wrist"] = 5; }),
         "robot.json: wrist: must be an object or null, got a number"},
        {"wrist missing a2", edited([](Json& j) {
             j["wrist"] = Json{{"a1Mm", 40},
                               {"theta3MinDeg", -180},
                               {"theta3MaxDeg", 180},
                               {"theta4MinDeg", -90},
                               {"theta4MaxDeg", 90}};
         }),
         "robot.json: wrist.a2Mm: missing"},
        {"invalid value", edited([](Json& j) { j["columns"]["C"]["linkMm"] = 150; }),
         "robot.json: columns.C.linkMm: link length 150 mm cannot reach the workspace centre, 155.9 mm away"},
        {"several problems", edited([](Json& j) {
             j.erase("name");
             j["colour"] = "red";
             j["columns"]["B"]["countsPerMm"] = true;
         }),
         "robot.json: name: missing\nrobot.json: columns.B.countsPerMm: must be a number, got a "
         "boolean\nrobot.json: colour: unknown key"},
    };
    return cases;
}

} // namespace

class TstProfile : public QObject {
    Q_OBJECT
private slots:
    void defaultFileIsThePrototype();
    void roundTrip_data();
    void roundTrip();
    void prototypeIsValid();
    void validationMessages_data();
    void validationMessages();
    void loadMessages_data();
    void loadMessages();
    void errorsNameTheField();
    void missingFile();
    void saveRefusesInvalidAndKeepsOldFile();
    void saveReportsUnwritablePath();
};

void TstProfile::defaultFileIsThePrototype() {
    const std::string path = defaultProfilePath();
    QVERIFY2(!path.empty(), "default profile not found");
    const ProfileLoad load = loadProfileFile(path);
    QVERIFY2(load.profile.has_value(), formatErrors(load.errors).c_str());
    QVERIFY(*load.profile == RobotProfile::thesisPrototype());
}

void TstProfile::roundTrip_data() {
    QTest::addColumn<int>("which");
    QTest::newRow("prototype") << 0;
    QTest::newRow("odd values with wrist") << 1;
}

void TstProfile::roundTrip() {
    QFETCH(int, which);
    RobotProfile p = RobotProfile::thesisPrototype();
    if (which == 1) {
        p.name = "odd \"quoted\" ünïcode";
        p.columns[1].linkMm = 231.123456789012;
        p.columns[2].effectorOffsetXMm = -12.3;
        p.columns[0].effectorOffsetYMm = 1.0 / 3.0;
        p.columns[0].maxTiltRad = 1.234567;
        p.columns[1].minTiltRad = 0.1;
        p.columns[2].direction = -1;
        p.singularityMarginRad = 0.2;
        p.minZMm = 5.5;
        p.wrist = WristProfile{41.5, 29.25, -2.0, 2.5, -1.0, 1.25};
    }
    QVERIFY(validate(p).empty());
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const std::string path = dir.filePath("p.json").toStdString();
    const std::string err = saveProfileFile(p, path);
    QVERIFY2(err.empty(), err.c_str());
    const ProfileLoad load = loadProfileFile(path);
    QVERIFY2(load.profile.has_value(), formatErrors(load.errors).c_str());
    QVERIFY(*load.profile == p);
    QVERIFY(!QFile::exists(QString::fromStdString(path + ".tmp")));
}

void TstProfile::prototypeIsValid() {
    const auto errors = validate(RobotProfile::thesisPrototype());
    QVERIFY2(errors.empty(), formatErrors(errors).c_str());
    RobotProfile p = withWrist();
    QVERIFY2(validate(p).empty(), formatErrors(validate(p)).c_str());
}

void TstProfile::validationMessages_data() {
    QTest::addColumn<int>("index");
    QTest::addColumn<QString>("expected");
    const auto& cases = validationCases();
    for (size_t i = 0; i < cases.size(); ++i)
        QTest::newRow(cases[i].name) << int(i) << QString::fromUtf8(cases[i].expected);
}

void TstProfile::validationMessages() {
    QFETCH(int, index);
    QFETCH(QString, expected);
    RobotProfile p = RobotProfile::thesisPrototype();
    validationCases()[size_t(index)].change(p);
    QCOMPARE(QString::fromStdString(formatErrors(validate(p))), expected);
    // The same profile saved and loaded gives the same messages, prefixed by the file, and no profile
    // (only where the bad value can be written to JSON: NaN and infinity cannot).
    if (expected.contains("finite number"))
        return;
    const ProfileLoad load = loadProfileFromJson(profileToJson(p), "robot.json");
    QVERIFY(!load.profile.has_value());
    QStringList lines = expected.split('\n');
    for (QString& l : lines)
        l.prepend("robot.json: ");
    QCOMPARE(QString::fromStdString(formatErrors(load.errors)), lines.join('\n'));
}

void TstProfile::loadMessages_data() {
    QTest::addColumn<int>("index");
    QTest::addColumn<QString>("expected");
    const auto& cases = loadCases();
    for (size_t i = 0; i < cases.size(); ++i)
        QTest::newRow(cases[i].name) << int(i) << QString::fromUtf8(cases[i].expected);
}

void TstProfile::loadMessages() {
    QFETCH(int, index);
    QFETCH(QString, expected);
    const ProfileLoad load = loadProfileFromJson(loadCases()[size_t(index)].text(), "robot.json");
    QVERIFY(!load.profile.has_value());
    QCOMPARE(QString::fromStdString(formatErrors(load.errors)), expected);
}

void TstProfile::errorsNameTheField() {
    RobotProfile p = RobotProfile::thesisPrototype();
    p.columns[2].linkMm = 150;
    const auto errors = validate(p);
    QCOMPARE(errors.size(), size_t(1));
    QCOMPARE(QString::fromStdString(errors[0].file), QString());
    QCOMPARE(QString::fromStdString(errors[0].field), QString("columns.C.linkMm"));
    Json j = prototypeJson();
    j["columns"]["B"]["heightMm"] = "tall";
    const ProfileLoad load = loadProfileFromJson(j.dump(), "x.json");
    QCOMPARE(load.errors.size(), size_t(1));
    QCOMPARE(QString::fromStdString(load.errors[0].file), QString("x.json"));
    QCOMPARE(QString::fromStdString(load.errors[0].field), QString("columns.B.heightMm"));
}

void TstProfile::missingFile() {
    const ProfileLoad load = loadProfileFile("/nonexistent/robot.json");
    QVERIFY(!load.profile.has_value());
    QCOMPARE(QString::fromStdString(formatErrors(load.errors)),
             QString("/nonexistent/robot.json: cannot open the profile: No such file or directory"));
}

void TstProfile::saveRefusesInvalidAndKeepsOldFile() {
    QTemporaryDir dir;
    const std::string path = dir.filePath("p.json").toStdString();
    QVERIFY(saveProfileFile(RobotProfile::thesisPrototype(), path).empty());
    RobotProfile bad = RobotProfile::thesisPrototype();
    bad.columns[1].linkMm = 0;
    QCOMPARE(QString::fromStdString(saveProfileFile(bad, path)),
             QString("not saved, the profile is invalid:\ncolumns.B.linkMm: link length must be positive, got 0 mm"));
    const ProfileLoad load = loadProfileFile(path);
    QVERIFY(load.profile.has_value());
    QVERIFY(*load.profile == RobotProfile::thesisPrototype());
}

void TstProfile::saveReportsUnwritablePath() {
    const std::string err = saveProfileFile(RobotProfile::thesisPrototype(), "/nonexistent/dir/p.json");
    QCOMPARE(QString::fromStdString(err),
             QString("cannot write /nonexistent/dir/p.json.tmp: No such file or directory"));
}

QTEST_APPLESS_MAIN(TstProfile)
#include "tst_profile.moc"
