// The thesis jobs in resources/jobs: load, generate, match the committed G-code, parse back, validate against the
// default profile.
#include "core/program/gcode_parser.h"
#include "core/program/gcode_writer.h"
#include "core/program/generator.h"
#include "core/program/program_validation.h"

#include <QtTest>

#include <fstream>
#include <sstream>

using namespace delta;

#define QCOMPARE_STR(actual, expected) QCOMPARE(QString::fromStdString(actual), QString::fromStdString(expected))

namespace {

const std::string kJobs = std::string(DELTA_SOURCE_DIR) + "/resources/jobs/";

RobotProfile defaultProfile() {
    const ProfileLoad load = loadProfileFile(defaultProfilePath());
    if (!load.profile)
        qFatal("default profile does not load: %s", load.errors.empty() ? "?" : load.errors[0].toString().c_str());
    return *load.profile;
}

std::string readText(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream os;
    os << in.rdbuf();
    return os.str();
}

// The committed .gcode must be what the generator makes; DELTA_UPDATE_JOBS=1 rewrites it.
bool matchesCommitted(const std::string& generated, const std::string& path) {
    if (qEnvironmentVariableIsSet("DELTA_UPDATE_JOBS")) {
        std::ofstream(path, std::ios::binary | std::ios::trunc) << generated;
        qInfo("wrote %s", path.c_str());
    }
    return readText(path) == generated;
}

} // namespace

class TstProgramJobs : public QObject {
    Q_OBJECT
private slots:
    void drawingJob();
    void pickPlaceJob();
    void jobsFailOnASmallerRobot();
};

void TstProgramJobs::drawingJob() {
    const RobotProfile profile = defaultProfile();
    const SketchLoad load = loadSketchFile(kJobs + "thesis-drawing.sketch.json");
    QVERIFY2(load.sketch, formatErrors(load.errors).c_str());
    const Sketch& sketch = *load.sketch;
    QCOMPARE(sketch.shapes.size(), std::size_t(3));
    const Eigen::Vector3d home = homePositionMm(profile);
    const DrawingProgram d = generateDrawing(sketch, home, home);
    qInfo("drawing: %zu strokes, %zu pen lifts, pen-up travel %.1f mm (given order %.1f mm), drawn %.1f mm",
          d.travel.strokes, d.travel.penLifts, d.travel.optimisedMm, d.travel.givenOrderMm, d.program.lengths().feedMm);
    // The square's perimeter plus both diagonals, plus the pen's vertical moves onto the paper.
    const double drawn = 4 * 60 + 2 * 60 * std::sqrt(2.0);
    QVERIFY(std::abs(d.program.lengths().feedMm - drawn - 20.0 * static_cast<double>(d.travel.penLifts)) < 1e-6);

    const std::string gcode = toGcode(d.program);
    const std::string path = kJobs + "thesis-drawing.gcode";
    QVERIFY2(matchesCommitted(gcode, path),
             "resources/jobs/thesis-drawing.gcode is stale: see resources/jobs/README.md");

    const GcodeParse parsed = parseGcodeFile(path, gcodeOptionsFor(profile));
    QVERIFY2(parsed.ok(), parsed.errorText(path).c_str());
    QCOMPARE_STR(compareProgram(d.program, parsed.program, 5e-4), std::string());
    const ProgramValidation v = validateProgram(parsed.program, profile);
    QVERIFY2(v.ok(), v.text().c_str());
    QVERIFY(v.movesChecked > 10);
}

void TstProgramJobs::pickPlaceJob() {
    const RobotProfile profile = defaultProfile();
    const PickPlaceLoad load = loadPickPlaceFile(kJobs + "thesis-pick-place.job.json");
    QVERIFY2(load.job, formatErrors(load.errors).c_str());
    const PickPlaceJob& job = *load.job;
    QCOMPARE(job.items.size(), std::size_t(3));
    for (std::size_t i = 0; i < 3; ++i) {
        // Stacked at the centre, one object height (20 mm) above the last.
        QCOMPARE(job.items[i].placeMm, Eigen::Vector3d(0, 0, 10 + 20.0 * static_cast<double>(i)));
        QVERIFY(std::abs(job.items[i].pickMm.head<2>().norm() - 40) < 1e-3);
    }
    const Eigen::Vector3d home = homePositionMm(profile);
    const Program p = generatePickPlace(job, home, home);
    const std::string gcode = toGcode(p);
    const std::string path = kJobs + "thesis-pick-place.gcode";
    QVERIFY2(matchesCommitted(gcode, path),
             "resources/jobs/thesis-pick-place.gcode is stale: see resources/jobs/README.md");

    GcodeOptions o = gcodeOptionsFor(profile);
    o.penMoves = false;
    const GcodeParse parsed = parseGcodeFile(path, o);
    QVERIFY2(parsed.ok(), parsed.errorText(path).c_str());
    QCOMPARE_STR(compareProgram(p, parsed.program, 5e-4), std::string());
    int grips = 0, releases = 0;
    for (const Step& s : parsed.program.steps) {
        grips += s.kind == StepKind::GripperClose;
        releases += s.kind == StepKind::GripperOpen;
    }
    QCOMPARE(grips, 3);
    QCOMPARE(releases, 4); // open at the start, then once per object
    const ProgramValidation v = validateProgram(parsed.program, profile);
    QVERIFY2(v.ok(), v.text().c_str());
}

void TstProgramJobs::jobsFailOnASmallerRobot() {
    // The same jobs on a robot with 200 mm links do not fit: the validator must say so.
    RobotProfile small = defaultProfile();
    for (ColumnProfile& c : small.columns)
        c.linkMm = 200;
    const Eigen::Vector3d home = homePositionMm(small);
    const Sketch sketch = *loadSketchFile(kJobs + "thesis-drawing.sketch.json").sketch;
    const ProgramValidation v = validateProgram(generateDrawing(sketch, home, home).program, small);
    QVERIFY(!v.ok());
    qInfo("%s", v.issues.front().message.c_str());
}

QTEST_GUILESS_MAIN(TstProgramJobs)
#include "tst_program_jobs.moc"
