// Tests of the Marlin delta geometry reader: the transcript's M503 (../shared/reference/marlin-2.1-delta-replies.txt)
// to a profile equal to one computed by hand, its IK/FK against the counts Marlin reported, trims moving the towers
// as Marlin's recalc_delta_settings does, the workspace of that robot, and malformed or missing lines refused.
#include "core/kinematics/kinematics.h"
#include "core/profile/marlin_geometry.h"

#include <QtTest>

#include <cmath>

using namespace delta;

namespace {

constexpr double kDeg = 3.141592653589793 / 180.0;

// The transcript's M503 reply, every line as Marlin sent it (the closing "ok P15 B3" is the protocol's, not here).
const std::vector<std::string> kM503 = {
    "echo:; Linear Units:",
    "echo:  G21 ; (mm)",
    "echo:; Temperature Units:",
    "echo:  M149 C ; Units in Celsius",
    "echo:; Steps per unit:",
    "echo:  M92 X80.00 Y80.00 Z80.00",
    "echo:; Max feedrates (units/s):",
    "echo:  M203 X500.00 Y500.00 Z500.00",
    "echo:; Max Acceleration (units/s2):",
    "echo:  M201 X9000.00 Y9000.00 Z9000.00",
    "echo:; Acceleration (units/s2) (P<print-accel> R<retract-accel> T<travel-accel>):",
    "echo:  M204 P3000.00 R3000.00 T3000.00",
    "echo:; Advanced (B<min_segment_time_us> S<min_feedrate> T<min_travel_feedrate> X<max_jerk> Y<max_jerk> "
    "Z<max_jerk>):",
    "echo:  M205 B20000.00 S0.00 T0.00 X10.00 Y10.00 Z10.00",
    "echo:; Delta (L<diagonal-rod> R<radius> H<height> S<seg-per-sec> XYZ<tower-angle-trim> ABC<rod-trim>):",
    "echo:  M665 L230.00 R124.00 H250.00 S200.00 X0.00 Y0.00 Z0.00 A0.00 B0.00 C0.00",
    "echo:; Endstop adjustment:",
    "echo:  M666 X0.00 Y0.00 Z0.00",
};

// The transcript's M503 with one line replaced (1-based line number).
std::vector<std::string> withLine(int line, const std::string& text) {
    std::vector<std::string> l = kM503;
    l[size_t(line - 1)] = text;
    return l;
}

constexpr int kM665Line = 16, kM666Line = 18, kM92Line = 6;

RobotProfile transcriptProfile() {
    const MarlinProfileRead r = profileFromMarlin(kM503);
    if (!r.profile)
        qFatal("transcript M503 refused: %s", r.errors.empty() ? "?" : r.errors.front().toString().c_str());
    return *r.profile;
}

} // namespace

class TstMarlinGeometry : public QObject {
    Q_OBJECT
private slots:
    void transcriptReadsAsReported();
    void transcriptProfileEqualsHandComputed();
    void countsAgreeWithTranscript();
    void trimsMoveTowersAsMarlin();
    void workspaceOfTheConnectedRobot();
    void malformedLinesRefusedWithField_data();
    void malformedLinesRefusedWithField();
    void missingCommandRefused();
    void bareM665ReplyLacksTheRest();
};

void TstMarlinGeometry::transcriptReadsAsReported() {
    const MarlinDeltaRead r = readMarlinDelta(kM503);
    QVERIFY(r.errors.empty());
    QVERIFY(r.delta);
    MarlinDelta want;
    want.rodMm = 230;
    want.radiusMm = 124;
    want.heightMm = 250;
    want.stepsPerMm = {80, 80, 80};
    QCOMPARE(*r.delta, want);
}

void TstMarlinGeometry::transcriptProfileEqualsHandComputed() {
    const RobotProfile p = transcriptProfile();
    // By hand, from M665 L230 R124 H250 (no trims), M666 X0 Y0 Z0, M92 X80 Y80 Z80:
    //   towers at R 124: A 210° (−124 cos 30°, −124 sin 30°) = (−107.38715, −62),
    //                    B 330° (+107.38715, −62), C 90° (0, 124);
    //   rods 230; carriage above the effector with it centred: sqrt(230² − 124²) = sqrt(37524) = 193.71113,
    //   so the home carriage height (our column height, drop 0) = 250 + 193.71113 = 443.71113;
    //   printable radius assumed (√3 − 1)·124 = 90.77430: max tilt asin((124 + 90.7743)/230) = 69.0353°,
    //   min tilt asin((124 − 90.7743)/230) = 8.3060°;
    //   travel: lowest carriage on the bed at the max tilt, 230 cos 69.0353° = 82.2922 above it:
    //   max drop 443.71113 − 82.2922 = 361.4190; 80 steps per mm.
    const double ax[3] = {-107.38715, 107.38715, 0}, ay[3] = {-62, -62, 124};
    for (int i = 0; i < kColumnCount; ++i) {
        const ColumnProfile& c = p.columns[size_t(i)];
        QVERIFY2(std::abs(c.axisXMm - ax[i]) < 1e-4, kColumnNames[i]);
        QVERIFY2(std::abs(c.axisYMm - ay[i]) < 1e-4, kColumnNames[i]);
        QCOMPARE(c.linkMm, 230.0);
        QVERIFY(std::abs(c.heightMm - 443.71113) < 1e-4);
        QCOMPARE(c.effectorOffsetXMm, 0.0);
        QCOMPARE(c.effectorOffsetYMm, 0.0);
        QCOMPARE(c.minDropMm, 0.0);
        QVERIFY(std::abs(c.maxDropMm - 361.4190) < 1e-3);
        QVERIFY(std::abs(c.maxTiltRad / kDeg - 69.0353) < 1e-3);
        QVERIFY(std::abs(c.minTiltRad / kDeg - 8.3060) < 1e-3);
        QCOMPARE(c.countsPerMm, 80.0);
        QCOMPARE(c.direction, 1);
    }
    QCOMPARE(p.minZMm, 0.0);
    QVERIFY(!p.wrist);
    QVERIFY(validate(p).empty());
}

void TstMarlinGeometry::countsAgreeWithTranscript() {
    // The transcript's M114 after G28: X:0.00 Y:0.00 Z:250.00 Count A:35497B:35497C:35497, and after
    // G1 X0 Y0 Z100: Z:100.00 Count A:23497B:23497C:23497. By hand: (250 + 193.71113) × 80 = 35496.89 → 35497,
    // (100 + 193.71113) × 80 = 23496.89 → 23497.
    const RobotProfile p = transcriptProfile();
    const Kinematics k(p);
    const struct {
        double z;
        double count;
    } reported[] = {{250, 35497}, {100, 23497}};
    for (const auto& r : reported) {
        const std::optional<Drops> d = k.inverse({0, 0, r.z});
        QVERIFY(d);
        Drops fromCounts;
        for (int i = 0; i < kColumnCount; ++i) {
            QCOMPARE(std::round(marlinCountFromDrop(p, i, (*d)[i])), r.count);
            fromCounts[i] = marlinDropFromCount(p, i, r.count);
        }
        const std::optional<Eigen::Vector3d> pos = k.forward(fromCounts);
        QVERIFY(pos);
        // One step is 1/80 mm of carriage; at the centre the effector follows the carriages 1:1.
        QVERIFY2((*pos - Eigen::Vector3d(0, 0, r.z)).norm() < 1.0 / 80, qPrintable(QString::number(pos->z())));
    }
    // Home is drop 0 on every column (where G28 leaves the carriages).
    const Drops home = *k.inverse({0, 0, 250});
    QVERIFY(home.cwiseAbs().maxCoeff() < 1e-9);
}

void TstMarlinGeometry::trimsMoveTowersAsMarlin() {
    // M665 X2 (tower A turned by +2°), C−1.5 (tower C's rod 1.5 mm shorter), M666 Y−0.8 (B's home 0.8 below its
    // switch).
    std::vector<std::string> l = withLine(kM665Line, "echo:  M665 L230.00 R124.00 H250.00 S200.00 X2.00 Y0.00 Z-1.00 "
                                                     "A0.00 B0.50 C-1.50");
    l[size_t(kM666Line - 1)] = "echo:  M666 X0.00 Y-0.80 Z0.00";
    const MarlinProfileRead r = profileFromMarlin(l);
    QVERIFY2(r.profile, r.errors.empty() ? "" : r.errors.front().toString().c_str());
    const RobotProfile& p = *r.profile;
    // A at 212°: (124 cos 212°, 124 sin 212°) = (−105.15796, −65.70999); C at 89°: (2.16410, 123.98111).
    QVERIFY(std::abs(p.columns[0].axisXMm - -105.15796) < 1e-4);
    QVERIFY(std::abs(p.columns[0].axisYMm - -65.70999) < 1e-4);
    QVERIFY(std::abs(p.columns[2].axisXMm - 2.16410) < 1e-4);
    QVERIFY(std::abs(p.columns[2].axisYMm - 123.98111) < 1e-4);
    QVERIFY(std::abs(p.columns[1].axisXMm - 107.38715) < 1e-4); // B untrimmed
    // Rods 230, 230.5, 228.5; each home carriage is H + sqrt(rod² − R²): B 250 + sqrt(230.5² − 124²) = 444.30453.
    QCOMPARE(p.columns[1].linkMm, 230.5);
    QCOMPARE(p.columns[2].linkMm, 228.5);
    QVERIFY(std::abs(p.columns[1].heightMm - 444.30453) < 1e-4);
    QCOMPARE(r.delta->endstopAdjMm[1], -0.8);
    // Marlin calls the pose G28 leaves (0, 0, H) whatever the trims: drop 0 on every column there.
    const Drops home = *Kinematics(p).inverse({0, 0, 250});
    QVERIFY(home.cwiseAbs().maxCoeff() < 1e-9);
    // And the trims are not ignored: the untrimmed profile puts the same pose elsewhere.
    QVERIFY(!(p == transcriptProfile()));
}

void TstMarlinGeometry::workspaceOfTheConnectedRobot() {
    const Kinematics k(transcriptProfile());
    // Issue 17 item 5: the thesis profile refuses (0, −80, 100); the Marlin robot (printable radius 90) reaches it.
    QVERIFY(!Kinematics(RobotProfile::thesisPrototype()).check({0, -80, 100}).ok());
    QVERIFY2(k.check({0, -80, 100}).ok(), k.check({0, -80, 100}).message.c_str());
    // Every direction at radius 90 is inside from the bed up to 216 (H less the 33.8 mm a carriage rises when the
    // effector goes 90 towards its tower: sqrt(230² − 34²) − sqrt(230² − 124²)); higher, that carriage would have to
    // go above where G28 left it.
    for (int a = 0; a < 360; a += 5)
        for (double z : {0.0, 100.0, 216.0})
            QVERIFY(k.check({90 * std::cos(a * kDeg), 90 * std::sin(a * kDeg), z}).ok());
    QCOMPARE(k.check({0, 90, 217}).reach, Reach::RunnerAboveTravel);
    // Above H the carriages would have to rise above where G28 left them: refused with the reason.
    const ReachCheck above = k.check({0, 0, 300});
    QCOMPARE(above.reach, Reach::RunnerAboveTravel);
    QVERIFY2(QString::fromStdString(above.message).contains("above its top limit"), above.message.c_str());
    // The transcript's G1 X0 Y−200 Z100 (Marlin clamped it to its radius) is refused, and below the bed too.
    QVERIFY(!k.check({0, -200, 100}).ok());
    QCOMPARE(k.check({0, 0, -1}).reach, Reach::BelowBed);
    // A move from the home to below it along the axis stays inside; one to (0, −200) leaves.
    QVERIFY(k.checkSegment({0, 0, 250}, {0, -80, 100}).ok);
    QVERIFY(!k.checkSegment({0, 0, 250}, {0, -200, 100}).ok);
}

void TstMarlinGeometry::malformedLinesRefusedWithField_data() {
    QTest::addColumn<int>("line");
    QTest::addColumn<QString>("text");
    QTest::addColumn<QString>("field");
    QTest::addColumn<QString>("why");
    QTest::newRow("not a number") << kM665Line << "echo:  M665 L230.00 Rabc H250.00 X0 Y0 Z0 A0 B0 C0"
                                  << "M665 R"
                                  << "'abc' is not a number";
    QTest::newRow("empty value") << kM665Line << "echo:  M665 L230.00 R124 H X0 Y0 Z0 A0 B0 C0"
                                 << "M665 H"
                                 << "'' is not a number";
    QTest::newRow("missing field") << kM665Line << "echo:  M665 L230.00 R124.00 H250.00 X0 Y0 Z0 A0 B0"
                                   << "M665 C"
                                   << "missing";
    QTest::newRow("unknown field") << kM665Line << "echo:  M665 L230 R124 H250 Q3 X0 Y0 Z0 A0 B0 C0"
                                   << "M665 Q"
                                   << "unknown field 'Q3'";
    QTest::newRow("twice") << kM665Line << "echo:  M665 L230 L231 R124 H250 X0 Y0 Z0 A0 B0 C0"
                           << "M665 L"
                           << "given twice";
    QTest::newRow("rod not positive") << kM665Line << "echo:  M665 L0 R124 H250 X0 Y0 Z0 A0 B0 C0"
                                      << "M665 L"
                                      << "must be positive";
    QTest::newRow("endstop above") << kM666Line << "echo:  M666 X0.00 Y0.40 Z0.00"
                                   << "M666 Y"
                                   << "must be ≤ 0";
    QTest::newRow("steps") << kM92Line << "echo:  M92 X80.00 Y-80.00 Z80.00"
                           << "M92 Y"
                           << "must be positive";
    QTest::newRow("m666 twice") << 17 << "echo:  M666 X0.00 Y0.00 Z0.00"
                                << "M666"
                                << "reported twice";
}

void TstMarlinGeometry::malformedLinesRefusedWithField() {
    QFETCH(int, line);
    QFETCH(QString, text);
    QFETCH(QString, field);
    QFETCH(QString, why);
    const MarlinProfileRead r = profileFromMarlin(withLine(line, text.toStdString()));
    QVERIFY(!r.profile); // nothing half-built
    QVERIFY(!r.delta);
    QVERIFY(!r.errors.empty());
    const Error& e = r.errors.front();
    QCOMPARE(QString::fromStdString(e.field), field);
    QVERIFY2(QString::fromStdString(e.why).contains(why), e.toString().c_str());
    QCOMPARE(e.file, std::string("M503"));
    // The line is the one of the bad field (the duplicate is found where it is said again).
    QCOMPARE(e.line, line == 17 ? 18 : line);
}

void TstMarlinGeometry::missingCommandRefused() {
    std::vector<std::string> l = kM503;
    l.erase(l.begin() + (kM666Line - 1));
    const MarlinProfileRead r = profileFromMarlin(l, {}, "robot M503");
    QVERIFY(!r.profile);
    QCOMPARE(r.errors.size(), size_t(1));
    QCOMPARE(r.errors[0].field, std::string("M666"));
    QCOMPARE(r.errors[0].line, 0);
    QCOMPARE(QString::fromStdString(r.errors[0].toString()),
             QStringLiteral("robot M503: M666: not in the reply: the firmware reported no M666 line"));
    // A rod shorter than the radius: Marlin's line reads, but our validation says why the profile is unusable.
    const MarlinProfileRead shortRod = profileFromMarlin(withLine(kM665Line, "M665 L100 R124 H250 X0 Y0 Z0 A0 B0 C0"));
    QVERIFY(!shortRod.profile);
    QVERIFY(!shortRod.errors.empty());
    QVERIFY2(QString::fromStdString(shortRod.errors[0].why).contains("cannot reach"),
             shortRod.errors[0].toString().c_str());
    // A printable radius given by the user must be positive.
    QVERIFY(!profileFromMarlin(kM503, MarlinAssumptions{-5.0}).profile);
}

void TstMarlinGeometry::bareM665ReplyLacksTheRest() {
    // The transcript's reply to a bare M665: no echo prefix, two leading spaces. It reads, but alone it is not a
    // profile (no M666, no M92): both are named.
    const MarlinDeltaRead r =
        readMarlinDelta({"  M665 L230.00 R124.00 H250.00 S200.00 X0.00 Y0.00 Z0.00 A0.00 B0.00 C0.00"}, "M665");
    QVERIFY(!r.delta);
    QCOMPARE(r.errors.size(), size_t(2));
    QCOMPARE(r.errors[0].field, std::string("M666"));
    QCOMPARE(r.errors[1].field, std::string("M92"));
    // With them appended it reads as the M503 did.
    const MarlinDeltaRead full = readMarlinDelta({"  M665 L230.00 R124.00 H250.00 S200.00 X0.00 Y0.00 Z0.00 A0.00 "
                                                  "B0.00 C0.00",
                                                  "M666 X0 Y0 Z0", "M92 X80 Y80 Z80"});
    QVERIFY(full.delta);
    QCOMPARE(*full.delta, *readMarlinDelta(kM503).delta);
}

QTEST_APPLESS_MAIN(TstMarlinGeometry)
#include "tst_marlin_geometry.moc"
