// The CAM subset (core/program/cam_lines.h): source lines as CAM, laser and plotter tools write them become the
// firmware's canonical lines in the RS-274 order of execution; what means nothing here is listed, what cannot be done
// is refused with the line, the column, the word and why; the job check (checkJob) judges the canonical lines by the
// firmware's rules (core/portable/command_rules.h).
#include "../data/cam/cam_corpus.h"
#include "core/portable/command_rules.h"
#include "core/portable/gcode_modal.h"
#include "core/program/cam_lines.h"
#include "core/program/job_check.h"
#include "core/program/program_validation.h"

#include <QFile>
#include <QtTest>

#include <cmath>
#include <string>
#include <vector>

using namespace delta;

namespace {

QString text(const std::string& s) {
    return QString::fromStdString(s);
}

// The canonical lines of `source` (one line per '\n'), each source line's joined by " | ", problems as "!<why>".
QStringList canonical(const std::string& source, const CamOptions& options = {},
                      const Eigen::Vector3d& startMm = {0, 0, 250}) {
    CamLines cam(options, startMm, {0, 0, 300});
    QStringList out;
    std::size_t pos = 0;
    std::uint64_t n = 0;
    while (pos <= source.size()) {
        std::size_t end = source.find('\n', pos);
        if (end == std::string::npos)
            end = source.size();
        if (end == pos && end == source.size())
            break;
        const CamLine l = cam.line(std::string_view(source).substr(pos, end - pos), ++n);
        QStringList parts;
        for (const std::string& c : l.commands)
            parts << text(c);
        if (!l.problem.empty())
            parts << "!" + text(l.problem);
        if (l.event.kind != CamEvent::Kind::None)
            parts << "@" + text(l.event.code) + (l.event.text.empty() ? QString() : ":" + text(l.event.text));
        if (l.afterEnd)
            parts << "~after end";
        out << parts.join(" | ");
        pos = end + 1;
    }
    return out;
}

ToolMapping preset(const char* spec) {
    ToolMapping m;
    std::string error;
    if (!ToolMapping::parse(spec, m, error))
        qFatal("%s", error.c_str());
    return m;
}

// The corpus file's text.
std::string corpusText(const char* name) {
    QFile f(QStringLiteral(DELTA_CAM_CORPUS_DIR "/") + QLatin1String(name));
    if (!f.open(QIODevice::ReadOnly))
        qFatal("cannot read %s", name);
    return f.readAll().toStdString();
}

CamOptions corpusOptions(const cam_corpus::File& file) {
    CamOptions o;
    o.tool = preset(file.tool);
    if (file.paperZMm > 0)
        o.paperZMm = file.paperZMm;
    return o;
}

// `startMm`: where the robot is (NaN: at home).
JobCheckResult check(const std::string& job, const CamOptions& options = {},
                     Eigen::Vector3d startMm = Eigen::Vector3d::Constant(NAN)) {
    JobTextLines lines(job, "cam.gcode");
    const RobotProfile profile = RobotProfile::thesisPrototype();
    JobCheckModel model;
    model.cam = options;
    return checkJob(lines, profile, std::isnan(startMm.x()) ? homePositionMm(profile) : startMm, model);
}

} // namespace

class TstCamLines : public QObject {
    Q_OBJECT
private slots:
    void severalModalGroupsOnOneLineRunInOrder() {
        QCOMPARE(canonical("G17 G21 G90 G94"), QStringList{"G21 | G90"});
        QCOMPARE(canonical("G90 G0 X1 Y1"), QStringList{"G90 | G0 X1 Y1"});
        QCOMPARE(canonical("G0 X1 G91"), QStringList{"G91 | G0 X1"}); // the distance mode before the motion
        QCOMPARE(canonical("G1 X5 F300 G4 P100"), QStringList{"G4 P100 | G1 X5 F300"});
        QCOMPARE(canonical("M3 M8"), QStringList{""}); // no tool mapping: both ignored
        QCOMPARE(canonical("G0 G1 X1"), QStringList{"!column 4: G0 and G1 are of one modal group: one of them a line"});
        QCOMPARE(canonical("G90 G91"),
                 QStringList{"!column 5: G90 and G91 are of one modal group: one of them a line"});
    }

    void modalMotionContinues() {
        QCOMPARE(canonical("G1 X1 F200\nX2 Y3\nG0 Z10\nX4"),
                 (QStringList{"G1 X1 F200", "G1 X2 Y3", "G0 Z10", "G0 X4"}));
        QCOMPARE(canonical("G2 X10 Y0 I5 J0 F100\nX0 Y0 I-5 J0"),
                 (QStringList{"G2 X10 Y0 I5 J0 F100", "G2 X0 Y0 I-5 J0"}));
        QCOMPARE(canonical("X1 Y1"), QStringList{"!column 1: coordinates without a motion command (G0, G1, G2 or G3)"});
        QCOMPARE(canonical("G1 X1 I3 F100"), QStringList{"!column 7: 'I' belongs to an arc (G2/G3), not to this line"});
    }

    void feedAndSpeedAlone() {
        // dxf2gcode writes the feed on a line of its own: it goes on the next feed move.
        QCOMPARE(canonical("F150\nG0 X1\nG1 X2\nG1 X3\nF200\nX4"),
                 (QStringList{"", "G0 X1", "G1 X2 F150", "G1 X3", "", "G1 X4 F200"}));
        QCOMPARE(canonical("S1000"), QStringList{""});
        QCOMPARE(canonical("F0"), QStringList{"!column 1: feed rate F must be positive"});
    }

    void numbersCaseSpacesNumbersAndChecksums() {
        QCOMPARE(canonical("G0 Z  15.000"), QStringList{"G0 Z15.000"});
        QCOMPARE(canonical("G1 X - 2.5 Y+3 F 100"), QStringList{"G1 X-2.5 Y3 F100"});
        QCOMPARE(canonical("n10g1x1.5y2f300"), QStringList{"G1 X1.5 Y2 F300"});
        QCOMPARE(canonical("N1 G90*17"), QStringList{"G90"});
        QCOMPARE(canonical("N1 G90*18"),
                 QStringList{"!column 7: checksum mismatch: the line says *18, its bytes give *17"});
        QCOMPARE(canonical("G90*17"), QStringList{"!column 4: checksum without a line number (N)"});
        QCOMPARE(canonical("G1 X1..2"), QStringList{"!column 5: malformed number"});
        QCOMPARE(canonical("G1 X1 & Y2"), QStringList{"!column 7: unexpected character '&'"});
        QCOMPARE(canonical("G1 (open"), QStringList{"!column 4: comment '(' is not closed"});
    }

    void delimitersAndTheByteOrderMark() {
        QCOMPARE(canonical("%\n\xEF\xBB\xBFG90\n%"), (QStringList{"", "!column 1: unexpected byte", ""}));
        QCOMPARE(canonical("\xEF\xBB\xBF%\nG90\n%  (end)"), (QStringList{"", "G90", ""}));
        QCOMPARE(canonical("\xEF\xBB\xBFG21 G90"), QStringList{"G21 | G90"});
        const JobCheckResult c = check("\xEF\xBB\xBF%\nG21 G90\nG28\n%\n");
        QVERIFY2(c.ok(), c.text().c_str());
    }

    void programEndPausesAndMessages() {
        QCOMPARE(canonical("G1 X1 F100 M0 (turn the paper)\nM1\nM117 Pen 2 now, please\nM2\nG1 X5\n\n; done"),
                 (QStringList{"G1 X1 F100 | M400 | @M0:turn the paper", "M400 | @M1", "@M117:Pen 2 now, please", "@M2",
                              "~after end", "", ""}));
        QCOMPARE(canonical("M30 G0 X1"), QStringList{"G0 X1 | @M30"}); // the stop after the motion
        QCOMPARE(canonical("M117 hello ; a comment"), QStringList{"@M117:hello"});
        const JobCheckResult c = check("G28\nG1 X0 Y0 Z250 F600\nM0\nM117 half way\nM30\nG1 X1\nG1 X2\n");
        QVERIFY2(c.ok(), c.text().c_str());
        QCOMPARE(c.commands, std::uint64_t(3)); // G28, G1 and the pause's M400
        QCOMPARE(text(c.cam.endText()),
                 QStringLiteral("program end at line 5; 2 lines with commands after it not sent"));
        QCOMPARE(text(c.camText()).split('\n').last(), QStringLiteral("1 pause (M0/M1), 1 message (M117)"));
    }

    void lineNumberResetsAreTheSenders() {
        // M110 in a file would renumber the firmware's lines under the sender: not sent, listed.
        QCOMPARE(canonical("M110 N0\nN5 M110 N100*121"), (QStringList{"", ""}));
        const JobCheckResult c = check("M110 N0\nG28\n");
        QVERIFY2(c.ok(), c.text().c_str());
        QCOMPARE(text(c.cam.ignoredText()), QStringLiteral("ignored: 1\u00d7 M110"));
    }

    void codesThatMeanNothingHereAreListed() {
        std::string job = "%\nG17 G21 G40 G49 G80 G90 G94 G91.1\nG64 P0.01\nG61\nT1 M6\nM3 S10000\n";
        for (int i = 0; i < 26; ++i)
            job += "M8\nG1 X" + std::to_string(i % 3) + " Y0 Z250 F600\n";
        job += "M9 M5\nG98\nM30\n%\n";
        const JobCheckResult c = check(job);
        QVERIFY2(c.ok(), c.text().c_str());
        QCOMPARE(text(c.cam.ignoredText()),
                 QStringLiteral("ignored: 1\u00d7 G17 G40 G49 G80 G94 G91.1, 1\u00d7 G64, "
                                "1\u00d7 G61, 1\u00d7 T1 M6, 1\u00d7 M3 S10000, 26\u00d7 M8, "
                                "1\u00d7 M9 M5, 1\u00d7 G98"));
    }

    void refusedPrecisely() {
        QCOMPARE(canonical("G20"), QStringList{"!" + text(portable::cam::kInchesRefused)});
        QCOMPARE(canonical("G21 G20 G90"),
                 QStringList{"!column 5: G21 and G20 are of one modal group: one of them a line"});
        QCOMPARE(canonical("G18"), QStringList{"!column 1: G18: XZ plane: arcs in the XY plane (G17) only"});
        QCOMPARE(canonical("G19 G2 X1"), QStringList{"!column 1: G19: YZ plane: arcs in the XY plane (G17) only"});
        QCOMPARE(canonical("G41 D1"), QStringList{"!column 1: G41: cutter compensation: not done here"});
        QCOMPARE(canonical("G1 X1 A3 F100"), QStringList{"!column 7: 'A': the robot moves X Y Z only"});
        QCOMPARE(canonical("G1 X1 E3 F100"), QStringList{"!column 7: 'E': no extruder here"});
        QCOMPARE(canonical("G93 G1 X1 F3"), QStringList{"!column 1: G93: inverse time feed: feeds in mm/min only"});
        QCOMPARE(canonical("M400 G1 X1"),
                 QStringList{"!column 1: M400 is a device command: alone on its line, not with G1"});
        QCOMPARE(canonical("G92 G1 X1"),
                 QStringList{"!column 5: G1 and G92 both take the axis words: one of them a line"});
        QCOMPARE(canonical("G55 G0 X1"),
                 QStringList{"!column 1: G55: work offset 2 is not set for this job (G54 is the paper height)"});
        // The check names the file's line, its text and why; a refused line changes nothing.
        const JobCheckResult c = check("G28\nG1 X0 Y0 Z250 F600\nG18 G91\nG1 X1\n");
        QCOMPARE(c.problemCount, std::uint64_t(1));
        QCOMPARE(text(c.problems.at(0).toString()),
                 QStringLiteral("line 3: 'G18 G91': column 1: G18: XZ plane: arcs in the XY plane (G17) only"));
    }

    void deviceCommandsGoAsWritten() {
        QCOMPARE(canonical("M280 P0 S90\nm400\nM665 CA10\nG28 X"),
                 (QStringList{"M280 P0 S90", "m400", "M665 CA10", "G28 X"}));
        QCOMPARE(canonical("G29"), QStringList{"G29"}); // the check refuses it: the parser, then the firmware's rules
        const JobCheckResult c = check("G29\n");
        QCOMPARE(text(c.problems.at(0).reason), QStringLiteral("column 1: unsupported command G29"));
        QCOMPARE(text(firmwareRefusal("G29")), QStringLiteral("the firmware does not know G29"));
    }

    void workOffsets() {
        CamOptions o;
        o.paperZMm = 200;
        // Z 0 is the paper: robot Z 200; cuts below it go below it.
        QCOMPARE(canonical("G0 X10 Y5 Z5\nG1 Z-0.5 F100\nG91 G1 Z1\nG90 G53 G0 Z250", o),
                 (QStringList{"G0 X10 Y5 Z205", "G1 Z199.5 F100", "G91 | G1 Z1", "G90 | G0 Z250"}));
        // G92: the position tracked; from (0, 0, 250) "G92 X0 Y0 Z0" makes it the origin.
        QCOMPARE(canonical("G92 X0 Y0 Z0\nG1 X10 Z-5 F100\nG92.1\nG0 Z240"),
                 (QStringList{"", "G1 X10 Z245 F100", "", "G0 Z240"}));
        QCOMPARE(canonical("G0 X5 Y5\nG92 X0 Y0\nG0 X1 Y1"), (QStringList{"G0 X5 Y5", "", "G0 X6 Y6"}));
        // G28 clears G92 and leaves the effector at home.
        QCOMPARE(canonical("G92 Z0\nG28\nG92 Z10\nG0 Z0"), (QStringList{"", "G28", "", "G0 Z290"}));
        CamOptions two;
        two.workOffsetsMm[1] = Eigen::Vector3d(1, 2, 180);
        QCOMPARE(canonical("G55 G0 X0 Y0 Z0\nG54 G0 X0 Y0 Z200", two), (QStringList{"G0 X1 Y2 Z180", "G0 X0 Y0 Z200"}));
        // The check validates after the offsets: the same file is reachable at the paper, not without it.
        const std::string job = "G21 G90\nG0 Z5\nG0 X10 Y10\nG1 Z-0.2 F100\nG1 X20\nG0 Z5\nM30\n";
        QVERIFY(!check(job).ok());
        QVERIFY2(check(job, o).ok(), check(job, o).text().c_str());
    }

    void toolPresets() {
        CamOptions servo;
        servo.tool = preset("servo-pen,down=95,up=35");
        QCOMPARE(
            canonical("M3 S90\nG1 X1 F100\nM5\nM3\nS120\nM5", servo),
            (QStringList{"M280 P0 S90", "G1 X1 F100", "M280 P0 S35", "M280 P0 S90", "M280 P0 S120", "M280 P0 S35"}));
        QCOMPARE(canonical("M3 S1000", servo),
                 QStringList{"!column 4: S1000: servo-pen takes M3 S as the servo angle, 0..180 degrees"});
        CamOptions spindle;
        spindle.tool = preset("spindle-pen");
        QCOMPARE(canonical("M3 S1000\nG1 X1 F100\nM5", spindle),
                 (QStringList{"M280 P0 S100", "G1 X1 F100", "M280 P0 S40"}));
        CamOptions z;
        z.tool = preset("spindle-pen:z,down=-0.3,up=2,plunge=120");
        z.paperZMm = 200;
        QCOMPARE(canonical("G1 X1 F900\nM3\nG1 X2\nM5\nG91\nM3", z),
                 (QStringList{"G1 X1 F900", "G1 Z199.7 F120", "G1 X2 F900", "G0 Z202", "G91",
                              "G90 | G1 Z199.7 F120 | G91"}));
        CamOptions laser;
        laser.tool = preset("laser-pen");
        QCOMPARE(canonical("M4 S0\nG0 X1\nG1 X2 S800 F500\nG1 X3\nG1 X4 S0\nG0 X0\nG1 X1 S500\nG0 X5\nM5", laser),
                 (QStringList{"", "G0 X1", "M280 P0 S100 | G1 X2 F500", "G1 X3", "M280 P0 S40 | G1 X4", "G0 X0",
                              "M280 P0 S100 | G1 X1", "M280 P0 S40 | G0 X5", ""}));
        const JobCheckResult c = check("G28\nG0 X0 Y0 Z250\nM3 S90\nG1 X5 F300\nM5\nM3 S90\nM5\n", servo);
        QVERIFY2(c.ok(), c.text().c_str());
        QCOMPARE(text(c.cam.mappedText()),
                 QStringLiteral("mapped: 2\u00d7 M3 S90 \u2192 M280 P0 S90, 2\u00d7 M5 \u2192 M280 P0 S35"));
    }

    void toolMappingSpecs() {
        ToolMapping m;
        std::string error;
        QVERIFY(!ToolMapping::parse("plotter", m, error));
        QCOMPARE(text(error),
                 QStringLiteral("tool mapping: unknown preset 'plotter' (none, servo-pen, spindle-pen, laser-pen)"));
        QVERIFY(!ToolMapping::parse("spindle-pen,down=200", m, error));
        QCOMPARE(text(error), QStringLiteral("tool mapping: down: a servo angle must be 0..180 degrees, got 200"));
        QVERIFY(!ToolMapping::parse("spindle-pen:q", m, error));
        QCOMPARE(text(error), QStringLiteral("tool mapping: pen 'q': expected servo or z"));
        QVERIFY(!ToolMapping::parse("laser-pen,speed=3", m, error));
        QCOMPARE(text(error), QStringLiteral("tool mapping: unknown option 'speed' (down, up, plunge)"));
        const ToolMapping z = preset("laser-pen:z,down=-1,up=4.5,plunge=90");
        QCOMPARE(text(z.name()), QStringLiteral("laser-pen:z,down=-1,up=4.5,plunge=90"));
        QVERIFY(preset(z.name().c_str()) == z);
        QCOMPARE(text(preset("servo-pen").describe()),
                 QStringLiteral("servo-pen: M3 S<angle> \u2192 M280 P0 S<angle>, M3 \u2192 M280 P0 S100, M5 \u2192 "
                                "M280 P0 S40"));
    }

    void corpusRunsAsWritten_data() {
        QTest::addColumn<int>("index");
        for (int i = 0; i < int(std::size(cam_corpus::kFiles)); ++i)
            QTest::newRow(cam_corpus::kFiles[i].name) << i;
    }

    // Each file of the corpus as written: the check passes it (with its options), its canonical lines are the ones
    // in <name>.canonical, and the report names what was ignored and mapped.
    void corpusRunsAsWritten() {
        QFETCH(int, index);
        const cam_corpus::File& file = cam_corpus::kFiles[index];
        const std::string job = corpusText(file.name);
        // From where the user jogged the robot to (over the paper), as the run starts from the robot's position.
        const Eigen::Vector3d start(0, 0, cam_corpus::kStartZMm);
        const JobCheckResult c = check(job, corpusOptions(file), start);
        QVERIFY2(c.ok(), c.text().c_str());
        QCOMPARE(text(c.cam.ignoredText()), QString::fromUtf8(file.ignored));
        QCOMPARE(text(c.cam.mappedText()), QString::fromUtf8(file.mapped));
        const QStringList got = canonical(job, corpusOptions(file), start);
        const std::string expectedName = std::string(file.name) + ".canonical";
        if (qEnvironmentVariableIsSet("DELTA_CAM_WRITE_CANONICAL")) { // to review a change of the normaliser
            QFile out(QStringLiteral(DELTA_CAM_CORPUS_DIR "/") + QString::fromStdString(expectedName));
            QVERIFY(out.open(QIODevice::WriteOnly));
            out.write((got.join('\n') + '\n').toUtf8());
        }
        QStringList expected = QString::fromStdString(corpusText(expectedName.c_str())).split('\n');
        expected.removeLast();
        QCOMPARE(got, expected);
        qInfo("%s: %d source lines, %llu wire commands, %s", file.name, int(got.size()),
              static_cast<unsigned long long>(c.commands), c.camText().c_str());
    }

    void everyTableCodeIsSentOrNamed() {
        // Each code of the table: a canonical line the firmware's rules pass, nothing (ignored, host), or a refusal.
        for (const portable::cam::Code& code : portable::cam::kCodes) {
            std::string name(1, code.letter);
            name += std::to_string(code.tenths / 10) + (code.tenths % 10 ? "." + std::to_string(code.tenths % 10) : "");
            CamOptions o;
            for (auto& w : o.workOffsetsMm)
                w = Eigen::Vector3d(0, 0, 0);
            CamLines cam(o, {0, 0, 250}, {0, 0, 300});
            const bool g = code.letter == 'G';
            const CamLine l = cam.line(name + (g && code.tenths == 40    ? " P1"
                                               : g && code.tenths == 920 ? " X0"
                                                                         : ""),
                                       1);
            if (code.handling == portable::cam::Handling::Refused) {
                QVERIFY2(!l.problem.empty(), name.c_str());
                continue;
            }
            QVERIFY2(l.problem.empty(), (name + ": " + l.problem).c_str());
            for (const std::string& c : l.commands)
                QVERIFY2(firmwareRefusal(c).empty(), (name + " -> " + c + ": " + firmwareRefusal(c)).c_str());
            if (code.handling == portable::cam::Handling::Ignored)
                QVERIFY2(!l.ignored.empty(), name.c_str());
        }
    }
};

QTEST_APPLESS_MAIN(TstCamLines)
#include "tst_cam_lines.moc"
