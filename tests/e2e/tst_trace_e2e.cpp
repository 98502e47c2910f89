// deltactl run --trace and deltactl contour as a user runs them, against deltasim on a real pty: the thesis drawing
// job traced at 100 Hz (the CSV's header, its rows at k × 10 ms, the position the forward kinematics of the counts,
// empty while not homed, no sample lost on a clean link), the contour report of that trace (--json shape, its
// figures consistent with the CSV), bad arguments and a bad trace refused with exit codes, and a firmware without
// Cap:TRACE refused before anything of the job (or the trace) is sent.
#include "deltactl_process.h"
#include "deltasim_process.h"

#include "core/analysis/contour_error.h"
#include "core/analysis/trace_csv.h"
#include "core/kinematics/kinematics.h"
#include "core/program/gcode_parser.h"
#include "core/program/program_validation.h"

#include <QFile>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QSocketNotifier>
#include <QTemporaryDir>
#include <QTest>

#include <cmath>
#include <fcntl.h>
#include <memory>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

using namespace delta;

namespace {

const QString kDrawingJob = QStringLiteral(DELTA_JOBS_DIR "/thesis-drawing.gcode");

QJsonObject jsonOf(const QByteArray& out) {
    return QJsonDocument::fromJson(out).object();
}

// A firmware of another kind on a pty of the test's own: Marlin's answers to the handshake (no Cap:TRACE), an ok
// for every other line, and every line it was sent kept.
class PlainMarlin : public QObject {
public:
    bool open(const QString& linkPath) {
        master_ = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
        if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0)
            return false;
        termios t{};
        tcgetattr(master_, &t);
        cfmakeraw(&t);
        tcsetattr(master_, TCSANOW, &t);
        const QString slave = QString::fromLocal8Bit(ptsname(master_));
        slave_ = ::open(slave.toLocal8Bit().constData(), O_RDWR | O_NOCTTY | O_NONBLOCK);
        tcgetattr(slave_, &t);
        cfmakeraw(&t);
        tcsetattr(slave_, TCSANOW, &t);
        QFile::remove(linkPath);
        if (!QFile::link(slave, linkPath))
            return false;
        notifier_ = std::make_unique<QSocketNotifier>(master_, QSocketNotifier::Read);
        connect(notifier_.get(), &QSocketNotifier::activated, this, [this] { read(); });
        return true;
    }
    ~PlainMarlin() override {
        notifier_.reset();
        if (master_ >= 0)
            ::close(master_);
        if (slave_ >= 0)
            ::close(slave_);
    }
    QStringList lines;

private:
    void read() {
        char buf[512];
        const ssize_t n = ::read(master_, buf, sizeof buf);
        if (n <= 0)
            return;
        rx_.append(buf, int(n));
        for (int nl = rx_.indexOf('\n'); nl >= 0; nl = rx_.indexOf('\n')) {
            const QByteArray line = rx_.left(nl).trimmed();
            rx_.remove(0, nl + 1);
            if (line.isEmpty())
                continue;
            lines << QString::fromLatin1(line);
            QByteArray reply;
            if (line.contains("M115"))
                reply = "FIRMWARE_NAME:Marlin 2.1.2 (test) SOURCE_CODE_URL:github.com/MarlinFirmware/Marlin "
                        "PROTOCOL_VERSION:1.0 MACHINE_TYPE:Delta EXTRUDER_COUNT:0\nCap:AUTOREPORT_POS:1\n"
                        "Cap:EMERGENCY_PARSER:1\n";
            else if (line.contains("M114"))
                reply = "X:0.00 Y:0.00 Z:300.00 E:0.00 Count A:0 B:0 C:0\n";
            reply += "ok\n";
            (void)!::write(master_, reply.constData(), size_t(reply.size()));
        }
    }
    int master_ = -1, slave_ = -1;
    std::unique_ptr<QSocketNotifier> notifier_;
    QByteArray rx_;
};

} // namespace

class TstTraceE2e : public QObject {
    Q_OBJECT
private slots:
    void drawingJobTracedAndJudged();
    void badArgumentsAndBadTrace();
    void firmwareWithoutTraceIsRefusedBeforeSending();
};

void TstTraceE2e::drawingJobTracedAndJudged() {
    DeltasimProcess sim;
    QString error;
    QVERIFY2(sim.start({QStringLiteral("--speed"), QStringLiteral("10")}, &error), qPrintable(error));
    DeltactlProcess deltactl(sim.dirPath());
    const QString csv = sim.dirPath() + QStringLiteral("/drawing-trace.csv");
    deltactl.start({QStringLiteral("run"), kDrawingJob, QStringLiteral("--trace"), csv, QStringLiteral("--trace-hz"),
                    QStringLiteral("100"), QStringLiteral("--port"), sim.linkPath(), QStringLiteral("--json")});
    QVERIFY(deltactl.finish(600000));
    const QByteArray out = deltactl.process.readAllStandardOutput();
    QVERIFY2(deltactl.process.exitCode() == 0, out + deltactl.process.readAllStandardError());
    const QJsonObject run = jsonOf(out);
    QVERIFY2(run.value("ok").toBool(), out);
    const QJsonObject trace = run.value("trace").toObject();
    QCOMPARE(trace.value("file").toString(), csv);
    QCOMPARE(trace.value("written").toBool(), true);
    QCOMPARE(trace.value("periodMs").toDouble(), 10.0);
    QCOMPARE(trace.value("lost").toDouble(), 0.0); // a clean pty loses nothing
    QCOMPARE(trace.value("malformed").toDouble(), 0.0);
    QVERIFY(trace.value("stopError").isNull());
    const double samples = trace.value("samples").toDouble();
    // The job runs about 100 s of simulated time: some 10 000 samples.
    QVERIFY2(samples > 5000, qPrintable(QString::number(samples)));

    // The file: the header, one row per sample at k × 10 ms, positions the FK of the counts.
    const TraceCsvRead read = readTraceCsvFile(csv.toStdString());
    QVERIFY2(read.ok(), read.error.toString().c_str());
    QFile f(csv);
    QVERIFY(f.open(QIODevice::ReadOnly));
    QCOMPARE(f.readLine().trimmed(), QByteArray("t_s,x_mm,y_mm,z_mm,count_a,count_b,count_c,set_a,set_b,set_c"));
    QCOMPARE(double(read.rows.size()), samples);
    const Kinematics k(RobotProfile::thesisPrototype());
    std::size_t unknown = 0, drawing = 0;
    bool homedSeen = false;
    for (std::size_t i = 0; i < read.rows.size(); ++i) {
        const TraceRow& r = read.rows[i];
        QVERIFY2(std::fabs(r.tS - 0.01 * double(i)) < 1e-6, qPrintable(QString("row %1 at %2 s").arg(i).arg(r.tS)));
        if (!r.posMm) {
            ++unknown;
            QVERIFY2(!homedSeen, "a row without a position after the robot homed");
            continue;
        }
        homedSeen = true;
        const std::optional<Eigen::Vector3d> fk = k.forwardCounts({r.counts[0], r.counts[1], r.counts[2]});
        QVERIFY(fk);
        QVERIFY2((*fk - *r.posMm).norm() < 1e-3, qPrintable(QString("row %1").arg(i)));
        // Following error: the set point is never far from the measured count while the job runs.
        for (int c = 0; c < 3; ++c)
            QVERIFY2(std::abs(r.setpoints[std::size_t(c)] - r.counts[std::size_t(c)]) < 2000,
                     qPrintable(QString("row %1 column %2").arg(i).arg(c)));
        if (std::fabs(r.posMm->z()) < 0.2)
            ++drawing;
    }
    // A fresh deltasim is not homed: the rows before the job's G28 finished have no position.
    QVERIFY(unknown > 0);
    QCOMPARE(trace.value("unknownPositions").toDouble(), double(unknown));
    QVERIFY2(drawing > 1000, qPrintable(QString::number(drawing)));

    // The contour report of this trace.
    DeltactlProcess contour(sim.dirPath());
    QCOMPARE(contour.run({QStringLiteral("contour"), kDrawingJob, csv, QStringLiteral("--json")}, 60000), 0);
    const QByteArray cout = contour.process.readAllStandardOutput();
    const QJsonObject rep = jsonOf(cout);
    QVERIFY2(rep.value("ok").toBool(), cout);
    QCOMPARE(rep.value("rows").toDouble(), samples);
    QCOMPARE(rep.value("unknownPositions").toDouble(), double(unknown));
    QCOMPARE(rep.value("samples").toDouble(), samples - double(unknown));
    QCOMPARE(rep.value("missingSamples").toDouble(), 0.0);
    const std::vector<TraceSample> known = knownSamples(read.rows);
    QVERIFY(std::fabs(rep.value("jobS").toDouble() - (known.back().tS - known.front().tS)) < 1e-9);
    const QJsonObject draw = rep.value("drawing").toObject(), all = rep.value("all").toObject();
    for (const char* key : {"samples", "rmsMm", "p95Mm", "maxMm"}) {
        QVERIFY2(draw.contains(key), key);
        QVERIFY2(all.contains(key), key);
    }
    QVERIFY(draw.value("rmsMm").toDouble() <= draw.value("p95Mm").toDouble() + 1e-12 ||
            draw.value("rmsMm").toDouble() <= draw.value("maxMm").toDouble());
    QVERIFY(draw.value("p95Mm").toDouble() <= draw.value("maxMm").toDouble());
    QVERIFY(draw.value("maxMm").toDouble() <= all.value("maxMm").toDouble());
    // The pen stays within a millimetre of the square and its diagonals (the figures themselves are issue 18's
    // benchmark in docs/performance.md).
    QVERIFY2(draw.value("maxMm").toDouble() < 1.0, cout);
    QVERIFY(draw.value("maxMm").toDouble() > 0);
    // The same figures from the CSV by core directly, the job parsed from where the trace's first known sample is.
    GcodeOptions o = gcodeOptionsFor(RobotProfile::thesisPrototype());
    o.startMm = known.front().posMm;
    const GcodeParse parse = parseGcodeFile(kDrawingJob.toStdString(), o);
    QVERIFY(parse.ok());
    const ContourResult direct = contourError(parse.program, known);
    QVERIFY(direct.ok());
    QCOMPARE(draw.value("maxMm").toDouble(), direct.report->drawing->maxMm);
    QCOMPARE(all.value("rmsMm").toDouble(), direct.report->all.rmsMm);
    // The worst places name lines of the job with their text, largest first, each a sample of the CSV.
    const QJsonArray worst = rep.value("worst").toArray();
    QVERIFY(!worst.isEmpty());
    QFile job(kDrawingJob);
    QVERIFY(job.open(QIODevice::ReadOnly));
    const QList<QByteArray> jobLines = job.readAll().split('\n');
    double previous = 1e9;
    for (const QJsonValue& v : worst) {
        const QJsonObject w = v.toObject();
        const int line = w.value("line").toInt();
        QVERIFY(line >= 1 && line <= jobLines.size());
        QCOMPARE(w.value("text").toString(), QString::fromLatin1(jobLines[line - 1].trimmed()));
        QVERIFY(w.value("distanceMm").toDouble() <= previous);
        previous = w.value("distanceMm").toDouble();
        const std::size_t s = std::size_t(w.value("sample").toDouble());
        QVERIFY(s < known.size());
        QCOMPARE(w.value("tS").toDouble(), known[s].tS);
    }
    QCOMPARE(worst.first().toObject().value("distanceMm").toDouble(), all.value("maxMm").toDouble());
    QVERIFY(rep.value("corners").toArray().size() >= 4); // the square's corners at least
    QVERIFY(rep.contains("maxOvershootMm") && rep.contains("missed"));

    // The text report says the same figures.
    QCOMPARE(contour.run({QStringLiteral("contour"), kDrawingJob, csv}, 60000), 0);
    const QString text = QString::fromUtf8(contour.process.readAllStandardOutput());
    QVERIFY2(text.contains(QStringLiteral("while drawing: RMS ")), qPrintable(text));
    QVERIFY2(text.contains(QStringLiteral("max %1 mm").arg(all.value("maxMm").toDouble(), 0, 'f', 4)),
             qPrintable(text));
    QVERIFY(sim.stop());
}

void TstTraceE2e::badArgumentsAndBadTrace() {
    QTemporaryDir dir;
    DeltactlProcess d(dir.path());
    const auto errOf = [&d] { return QString::fromLocal8Bit(d.process.readAllStandardError()); };
    QCOMPARE(d.run({QStringLiteral("run"), kDrawingJob, QStringLiteral("--trace"), dir.filePath("t.csv"),
                    QStringLiteral("--trace-hz"), QStringLiteral("0")},
                   30000),
             2);
    QCOMPARE(errOf().trimmed(),
             QStringLiteral("deltactl run: --trace-hz must be a whole number from 1 to 200, got '0'"));
    QCOMPARE(d.run({QStringLiteral("run"), kDrawingJob, QStringLiteral("--trace-hz"), QStringLiteral("50")}, 30000), 2);
    QCOMPARE(errOf().trimmed(), QStringLiteral("deltactl run: --trace-hz needs --trace FILE.csv"));
    QCOMPARE(d.run({QStringLiteral("contour"), kDrawingJob}, 30000), 2);
    QVERIFY(
        errOf().contains(QStringLiteral("expected JOB.gcode TRACE.csv, got 1 argument (see deltactl contour --help)")));

    const QString bad = dir.filePath("bad.csv");
    QFile f(bad);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write(
        "t_s,x_mm,y_mm,z_mm,count_a,count_b,count_c,set_a,set_b,set_c\n0,1,2,3,4,5,6,7,8,9\n0.01,1,2,,4,5,6,7,8,9\n");
    f.close();
    QCOMPARE(d.run({QStringLiteral("contour"), kDrawingJob, bad}, 30000), 1);
    QCOMPARE(errOf().trimmed(), QStringLiteral("deltactl contour: %1:3: z_mm: not a finite number: '' (x, y and z are "
                                               "all numbers, or all empty when unknown)")
                                    .arg(bad));
    QCOMPARE(d.run({QStringLiteral("contour"), kDrawingJob, bad, QStringLiteral("--json")}, 30000), 1);
    const QJsonObject j = jsonOf(d.process.readAllStandardOutput());
    QCOMPARE(j.value("ok").toBool(true), false);
    QCOMPARE(j.value("exit").toInt(), 1);
    QVERIFY(j.value("error").toString().startsWith(bad + ":3: z_mm"));
    // Only rows without a position: nothing to compare, said so.
    QVERIFY(f.open(QIODevice::WriteOnly | QIODevice::Truncate));
    f.write("t_s,x_mm,y_mm,z_mm,count_a,count_b,count_c,set_a,set_b,set_c\n0,,,,4,5,6,7,8,9\n");
    f.close();
    QCOMPARE(d.run({QStringLiteral("contour"), kDrawingJob, bad}, 30000), 1);
    QVERIFY(errOf().contains(QStringLiteral("no sample with a known position (1 rows")));
}

void TstTraceE2e::firmwareWithoutTraceIsRefusedBeforeSending() {
    QTemporaryDir dir;
    PlainMarlin marlin;
    const QString link = dir.filePath("marlin");
    QVERIFY(marlin.open(link));
    DeltactlProcess d(dir.path());
    const QString csv = dir.filePath("t.csv");
    const DeltactlProcess::Outcome o = d.runPumping(
        {QStringLiteral("run"), kDrawingJob, QStringLiteral("--trace"), csv, QStringLiteral("--port"), link}, 60000);
    QVERIFY2(o.ended, qPrintable(o.output));
    QCOMPARE(d.process.exitCode(), 5);
    QVERIFY2(o.output.contains(QStringLiteral("deltactl run: cannot trace: the firmware (Marlin 2.1.2 (test)) has no "
                                              "trace (no Cap:TRACE in its M115); nothing sent. Run without --trace")),
             qPrintable(o.output));
    QVERIFY(!QFile::exists(csv));
    // Nothing of the job, and no trace command, reached the firmware.
    for (const QString& l : marlin.lines) {
        QVERIFY2(!l.contains(QLatin1String("M1109")), qPrintable(l));
        QVERIFY2(!l.contains(QLatin1String("G28")) && !l.contains(QLatin1String("G1 ")) &&
                     !l.contains(QLatin1String("G0 ")),
                 qPrintable(l));
    }
    QVERIFY(!marlin.lines.isEmpty()); // it did talk to it (the handshake)
}

QTEST_MAIN(TstTraceE2e)
#include "tst_trace_e2e.moc"
