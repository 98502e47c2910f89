// deltactl contour JOB.gcode TRACE.csv: how far the path the robot drew (a trace file of run --trace) left
// the job's commanded path — core/analysis/contour_error's report, as text or --json.
#include "app/deltactl/cli.h"

#include "core/analysis/contour_error.h"
#include "core/analysis/trace_csv.h"
#include "core/analysis/trace_report.h"
#include "core/base/number_format.h"

#include <QFile>
#include <QJsonArray>

#include <cmath>
#include <optional>

namespace delta::cli {

namespace {

QJsonObject pointJson(const Eigen::Vector3d& p) {
    return {{"xMm", p.x()}, {"yMm", p.y()}, {"zMm", p.z()}};
}

QString pointText(const Eigen::Vector3d& p) {
    return QStringLiteral("(%1, %2, %3)").arg(num(p.x(), 3), num(p.y(), 3), num(p.z(), 3));
}

QJsonValue optionalJson(const std::optional<double>& v) {
    return v ? QJsonValue(*v) : QJsonValue(QJsonValue::Null);
}

QJsonValue figuresJson(const std::optional<ContourFigures>& f) {
    if (!f)
        return QJsonValue(QJsonValue::Null);
    return QJsonObject{{"samples", double(f->samples)}, {"rmsMm", f->rmsMm}, {"p95Mm", f->p95Mm}, {"maxMm", f->maxMm}};
}

QString figuresText(const std::optional<ContourFigures>& f) {
    if (!f)
        return QStringLiteral("unknown (no sample near a drawing move)");
    return QStringLiteral("RMS %1 mm, p95 %2 mm, max %3 mm (%4 samples)")
        .arg(num(f->rmsMm, 4), num(f->p95Mm, 4), num(f->maxMm, 4))
        .arg(f->samples);
}

// Samples missing from the trace's times: the smallest step between rows is the period; a step of
// n periods has n − 1 samples missing (lost on the link, or rows left out).
std::size_t missingSamples(const std::vector<TraceRow>& rows, double& periodS) {
    periodS = 0;
    for (std::size_t i = 1; i < rows.size(); ++i) {
        const double dt = rows[i].tS - rows[i - 1].tS;
        if (periodS == 0 || dt < periodS)
            periodS = dt;
    }
    std::size_t missing = 0;
    for (std::size_t i = 1; periodS > 0 && i < rows.size(); ++i)
        missing += std::size_t(std::max(0.0, std::round((rows[i].tS - rows[i - 1].tS) / periodS) - 1));
    return missing;
}

QStringList sourceLines(const QString& path) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly))
        return {};
    return QString::fromUtf8(f.readAll()).split(QLatin1Char('\n'));
}

QString lineText(const QStringList& lines, std::uint32_t line) {
    return line >= 1 && line <= std::uint32_t(lines.size()) ? lines[int(line - 1)].trimmed() : QString();
}

int fail(bool json, const QString& why) {
    if (json)
        printJson({{"ok", false}, {"error", why}, {"exit", kFailed}});
    else
        err(QStringLiteral("deltactl contour: %1").arg(why));
    return kFailed;
}

struct Inputs {
    std::vector<TraceRow> rows;
    TraceJudgement judged;
};

QByteArray readFile(const QString& path, QString& error) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly)) {
        error = QStringLiteral("%1: cannot read it: %2").arg(path, f.errorString());
        return {};
    }
    return f.readAll();
}

// Reads the trace and the job and judges the one against the other.
int readInputs(const Args& args, const RobotProfile& profile, Inputs& in) {
    const bool json = args.flag("--json");
    const QString job = args.positionals()[0], trace = args.positionals()[1];
    TraceCsvRead t = readTraceCsvFile(trace.toStdString());
    if (!t.ok())
        return fail(json, QString::fromStdString(t.error.toString()));
    in.rows = std::move(t.rows);
    QString error;
    const QByteArray gcode = readFile(job, error);
    if (!error.isEmpty())
        return fail(json, error);
    in.judged =
        judgeTrace(std::string_view(gcode.constData(), std::size_t(gcode.size())), job.toStdString(), profile, in.rows);
    if (!in.judged.ok()) {
        Error e = in.judged.error;
        if (e.field == "trace") { // about the trace file: name it
            e.file = trace.toStdString();
            e.field.clear();
        }
        return fail(json, QString::fromStdString(e.toString()));
    }
    return kOk;
}

QJsonObject reportJson(const Inputs& in, const ContourReport& r, const QStringList& src, std::size_t missing,
                       double periodS) {
    QJsonArray worst, corners, missed;
    for (const ContourPlace& w : r.worst)
        worst.append(QJsonObject{{"line", double(w.line)},
                                 {"text", lineText(src, w.line)},
                                 {"sample", double(w.sample)},
                                 {"tS", w.tS},
                                 {"distanceMm", w.distanceMm},
                                 {"at", pointJson(w.posMm)}});
    for (const ContourCorner& c : r.corners)
        corners.append(QJsonObject{{"line", double(c.line)},
                                   {"at", pointJson(c.atMm)},
                                   {"turnDeg", c.turnDeg},
                                   {"overshootMm", c.overshootMm},
                                   {"closestMm", optionalJson(c.closestMm)}});
    for (const MissedPoint& m : r.missed)
        missed.append(QJsonObject{{"line", double(m.line)},
                                  {"text", lineText(src, m.line)},
                                  {"at", pointJson(m.atMm)},
                                  {"closestMm", optionalJson(m.closestMm)}});
    return {{"rows", double(in.rows.size())},
            {"samples", double(in.judged.samples.size())},
            {"unknownPositions", double(in.rows.size() - in.judged.samples.size())},
            {"missingSamples", double(missing)},
            {"periodS", periodS},
            {"jobS", r.jobS},
            {"drawing", figuresJson(r.drawing)},
            {"all", figuresJson(r.all)},
            {"maxOvershootMm", optionalJson(r.maxOvershootMm)},
            {"corners", corners},
            {"worst", worst},
            {"missed", missed},
            {"relocations", double(r.relocations)}};
}

void printReport(const QString& job, const QString& trace, const Inputs& in, const ContourReport& r,
                 const QStringList& src, std::size_t missing) {
    out(QStringLiteral("contour of %1 against %2: %3 samples over %4 s")
            .arg(trace, job)
            .arg(in.judged.samples.size())
            .arg(num(r.jobS, 2)));
    if (in.rows.size() != in.judged.samples.size())
        out(QStringLiteral("  %1 rows without a known position (not homed) left out")
                .arg(in.rows.size() - in.judged.samples.size()));
    if (missing > 0)
        out(QStringLiteral("  %1 samples missing from the trace's times (lost)").arg(missing));
    out(QStringLiteral("while drawing: %1").arg(figuresText(r.drawing)));
    out(QStringLiteral("all moves:     %1").arg(figuresText(r.all)));
    out(QStringLiteral("corners: %1, largest overshoot %2")
            .arg(r.corners.size())
            .arg(r.maxOvershootMm ? num(*r.maxOvershootMm, 4) + QStringLiteral(" mm")
                                  : QStringLiteral("none (no corner)")));
    out(QStringLiteral("worst places:"));
    for (const ContourPlace& w : r.worst)
        out(QStringLiteral("  line %1: %2 mm at %3 s %4  %5")
                .arg(w.line)
                .arg(num(w.distanceMm, 4), num(w.tS, 3), pointText(w.posMm), lineText(src, w.line)));
    out(QStringLiteral("corners cut (commanded points never reached within 0.1 mm): %1").arg(r.missed.size()));
    for (const MissedPoint& m : r.missed)
        out(QStringLiteral("  line %1: %2 closest %3  %4")
                .arg(m.line)
                .arg(pointText(m.atMm),
                     m.closestMm ? num(*m.closestMm, 4) + QStringLiteral(" mm") : QStringLiteral("unknown"),
                     lineText(src, m.line)));
}

int runContour(const QStringList& argv) {
    const Args args("contour", argv, {"--profile"}, {"--json"});
    if (!args.parsed())
        return kUsage;
    if (!args.expectPositionals(2, "JOB.gcode TRACE.csv"))
        return kUsage;
    const auto lp = loadProfile(args);
    if (!lp)
        return kFailed;
    Inputs in;
    if (const int c = readInputs(args, lp->profile, in); c != kOk)
        return c;
    const QString job = args.positionals()[0], trace = args.positionals()[1];
    const ContourReport& report = *in.judged.report;
    const QStringList src = sourceLines(job);
    double periodS = 0;
    const std::size_t missing = missingSamples(in.rows, periodS);
    if (args.flag("--json")) {
        QJsonObject o = reportJson(in, report, src, missing, periodS);
        o.insert(QStringLiteral("ok"), true);
        o.insert(QStringLiteral("job"), job);
        o.insert(QStringLiteral("trace"), trace);
        printJson(o);
    } else {
        printReport(job, trace, in, report, src, missing);
    }
    return kOk;
}

} // namespace

void registerAnalysisCommands(Registry& registry) {
    registry.add({"contour", "Analysis", "contour JOB.gcode TRACE.csv [--profile FILE] [--json]",
                  "how far the drawn path (a run --trace file) left the job's commanded path",
                  "Compares each sample of the trace with the job's moves (core/analysis/contour_error,\n"
                  "docs/contour-error.md): RMS, 95th percentile and maximum distance while drawing and over all\n"
                  "moves, corner overshoot, the worst places with their source lines, the commanded points never\n"
                  "reached within 0.1 mm (corners cut) and the job time. Rows without a known position are left\n"
                  "out; samples missing from the trace's times are counted. Exit 1 names the file, line and field\n"
                  "of bad input.",
                  runContour});
}

} // namespace delta::cli
