// deltactl's calibration commands: plan (measurement points), accuracy (thesis §7.1 on the robot or from a file),
// calibrate (LM fit of the geometry).
#include "app/deltactl/cli.h"

#include "core/base/atomic_file.h"
#include "core/calibration/accuracy.h"
#include "core/calibration/calibration.h"
#include "core/calibration/measurement_plan.h"
#include "core/calibration/true_geometry.h"
#include "core/kinematics/kinematics.h"
#include "device/measurement_run.h"
#include "device/robot_session.h"

#include <QEventLoop>
#include <QFile>
#include <QJsonArray>
#include <QRegularExpression>
#include <QTimer>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

namespace delta::cli {

namespace {

using namespace delta::device;

// Exit codes beyond the shared 0..3 (docs/calibration.md); 4..6 as the device commands.
enum CalibrationExit : int {
    kNoConnection = 4,
    kRefused = 5,
    kLinkLost = 6,
    kFitRefused = 7, // the fit was computed but is worse, ill-conditioned or invalid: nothing saved
};

const QStringList kValueOptions = {"--profile", "--port",   "--baud", "--feed",          "--targets", "--measured",
                                   "--out",     "--points", "--fit",  "--true-geometry", "--count"};
const QStringList kFlags = {"--json", "--save"};

int fail(const Args& args, int code, const QString& why) {
    if (args.flag("--json"))
        printJson({{"ok", false}, {"error", why}, {"exit", code}});
    else
        err(QStringLiteral("deltactl %1: %2").arg(args.command(), why));
    return code;
}

// "x,y,z;x,y,z" or a file with one "x,y,z" (or "x y z") a line; '#' starts a comment.
std::optional<std::vector<Eigen::Vector3d>> parseTargets(const QString& spec, QString* error) {
    QStringList items;
    QString source;
    if (QFile::exists(spec)) {
        QFile f(spec);
        if (!f.open(QIODevice::ReadOnly)) {
            *error = spec + ": cannot open: " + f.errorString();
            return std::nullopt;
        }
        items = QString::fromUtf8(f.readAll()).split(QLatin1Char('\n'));
        source = spec;
    } else {
        items = spec.split(QLatin1Char(';'));
        source = QStringLiteral("--targets");
    }
    std::vector<Eigen::Vector3d> targets;
    for (int i = 0; i < items.size(); ++i) {
        const QString item = items[i].section(QLatin1Char('#'), 0, 0).trimmed();
        if (item.isEmpty())
            continue;
        const QStringList parts = item.split(QRegularExpression(QStringLiteral("[,\\s]+")), Qt::SkipEmptyParts);
        const QString where = source == QLatin1String("--targets") ? QStringLiteral("--targets: target %1").arg(i + 1)
                                                                   : QStringLiteral("%1:%2").arg(source).arg(i + 1);
        if (parts.size() != 3) {
            *error = QStringLiteral("%1: expected x,y,z (mm), got '%2'").arg(where, item);
            return std::nullopt;
        }
        Eigen::Vector3d p;
        for (int k = 0; k < 3; ++k) {
            bool ok = false;
            p[k] = parts[k].toDouble(&ok);
            if (!ok || !std::isfinite(p[k])) {
                *error = QStringLiteral("%1: %2 '%3' is not a number").arg(where, QString(QChar('x' + k)), parts[k]);
                return std::nullopt;
            }
        }
        targets.push_back(p);
    }
    if (targets.empty()) {
        *error = source + ": no targets";
        return std::nullopt;
    }
    return targets;
}

// The points file: CSV, one row per target (header first), measured columns may be empty.
const QString kPointsHeader =
    QStringLiteral("targetX,targetY,targetZ,setA,setB,setC,countA,countB,countC,measuredX,measuredY,measuredZ");

struct PointRow {
    AccuracySample sample;
    bool hasMeasured = false;
};

std::optional<std::vector<PointRow>> readPoints(const QString& path, QString* error) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly)) {
        *error = path + ": cannot open: " + f.errorString();
        return std::nullopt;
    }
    const QStringList lines = QString::fromUtf8(f.readAll()).split(QLatin1Char('\n'));
    const QStringList names = kPointsHeader.split(QLatin1Char(','));
    std::vector<PointRow> rows;
    bool headerSeen = false;
    for (int i = 0; i < lines.size(); ++i) {
        const QString line = lines[i].section(QLatin1Char('#'), 0, 0).trimmed();
        if (line.isEmpty())
            continue;
        const QString where = QStringLiteral("%1:%2").arg(path).arg(i + 1);
        if (!headerSeen) {
            if (QString(line).remove(QLatin1Char(' ')) != kPointsHeader) {
                *error = where + ": expected the header '" + kPointsHeader + "'";
                return std::nullopt;
            }
            headerSeen = true;
            continue;
        }
        const QStringList cells = line.split(QLatin1Char(','));
        if (cells.size() != names.size()) {
            *error = QStringLiteral("%1: %2 fields, expected %3").arg(where).arg(cells.size()).arg(names.size());
            return std::nullopt;
        }
        double v[12];
        bool present[12];
        for (int k = 0; k < 12; ++k) {
            const QString c = cells[k].trimmed();
            present[k] = !c.isEmpty();
            bool ok = true;
            v[k] = present[k] ? c.toDouble(&ok) : 0;
            if (!ok || !std::isfinite(v[k])) {
                *error = QStringLiteral("%1: %2: '%3' is not a number").arg(where, names[k], c);
                return std::nullopt;
            }
            if (!present[k] && k < 9) {
                *error = QStringLiteral("%1: %2: missing").arg(where, names[k]);
                return std::nullopt;
            }
        }
        const int measuredPresent = int(present[9]) + int(present[10]) + int(present[11]);
        if (measuredPresent != 0 && measuredPresent != 3) {
            *error = where + ": give all three measured coordinates or none";
            return std::nullopt;
        }
        PointRow row;
        row.sample.target = {v[0], v[1], v[2]};
        row.sample.setPointCounts = {v[3], v[4], v[5]};
        row.sample.reachedCounts = {v[6], v[7], v[8]};
        row.sample.measured = {v[9], v[10], v[11]};
        row.hasMeasured = measuredPresent == 3;
        rows.push_back(row);
    }
    if (!headerSeen || rows.empty()) {
        *error = path + ": no points";
        return std::nullopt;
    }
    return rows;
}

QString pointsCsv(const std::vector<PointRow>& rows) {
    QString s = kPointsHeader + QLatin1Char('\n');
    for (const PointRow& r : rows) {
        const AccuracySample& a = r.sample;
        QStringList cells{num(a.target.x()), num(a.target.y()), num(a.target.z())};
        for (int c = 0; c < kColumnCount; ++c)
            cells << num(a.setPointCounts[c], 0);
        for (int c = 0; c < kColumnCount; ++c)
            cells << num(a.reachedCounts[c], 0);
        for (int k = 0; k < 3; ++k)
            cells << (r.hasMeasured ? num(a.measured[k], 4) : QString());
        s += cells.join(QLatin1Char(',')) + QLatin1Char('\n');
    }
    return s;
}

QJsonObject reportJson(const std::vector<AccuracySample>& samples, const AccuracyReport& report) {
    QJsonArray rows;
    for (size_t i = 0; i < samples.size(); ++i) {
        const AccuracySample& s = samples[i];
        const AccuracyRow& r = report.rows[i];
        rows.append(
            QJsonObject{{"target", QJsonArray{s.target.x(), s.target.y(), s.target.z()}},
                        {"measured", QJsonArray{s.measured.x(), s.measured.y(), s.measured.z()}},
                        {"setPointCounts", QJsonArray{s.setPointCounts[0], s.setPointCounts[1], s.setPointCounts[2]}},
                        {"reachedCounts", QJsonArray{s.reachedCounts[0], s.reachedCounts[1], s.reachedCounts[2]}},
                        {"columnErrorPercent",
                         QJsonArray{r.columnErrorPercent[0], r.columnErrorPercent[1], r.columnErrorPercent[2]}},
                        {"errorMm", QJsonArray{r.error.x(), r.error.y(), r.error.z()}}});
    }
    return {{"rows", rows},
            {"meanSquareMm2", QJsonArray{report.meanSquareMm2.x(), report.meanSquareMm2.y(), report.meanSquareMm2.z()}},
            {"rmsMm", report.rmsMm}};
}

// ---- the robot part of `accuracy`: MeasurementRun on a session over --port ----

int stopExit(MeasurementRun::Stop stop) {
    switch (stop) {
    case MeasurementRun::Stop::OutsideWorkspace:
        return kUnreachable;
    case MeasurementRun::Stop::Refused:
        return kRefused;
    case MeasurementRun::Stop::LinkLost:
        return kLinkLost;
    case MeasurementRun::Stop::TimedOut:
    case MeasurementRun::Stop::Failed:
        break;
    }
    return kFailed;
}

// Connects over --port and waits (10 s at most) until the session is settled.
int connectSession(const Args& args, RobotSession& session) {
    bool ok = true;
    const int baud = args.value("--baud").value_or(QStringLiteral("115200")).toInt(&ok);
    if (!ok || baud <= 0)
        return fail(args, kUsage, QStringLiteral("--baud must be a positive number"));
    QEventLoop loop;
    int code = kOk;
    QString why;
    QTimer poll;
    QObject::connect(&poll, &QTimer::timeout, &loop, [&] {
        if (session.settled())
            loop.quit();
    });
    QObject::connect(&session, &RobotSession::connectionFailed, &loop, [&](const QString& w) {
        code = kNoConnection;
        why = w;
        loop.quit();
    });
    QTimer::singleShot(10000, &loop, [&] {
        code = kNoConnection;
        why = QStringLiteral("no answer within 10 s");
        loop.quit();
    });
    if (const Result r = session.connectTo(*args.value("--port"), baud); !r)
        return fail(args, kNoConnection, r.message());
    poll.start(10);
    loop.exec();
    if (code != kOk)
        return fail(args, code, QStringLiteral("connecting: ") + why);
    return kOk;
}

int runOnRobot(const Args& args, const RobotProfile& profile, const std::vector<Eigen::Vector3d>& targets,
               const std::optional<RobotProfile>& truth, std::vector<PointRow>& rows) {
    const auto feed = args.value("--feed") ? args.numberOption("--feed") : std::optional<double>(20.0);
    if (!feed || !(*feed > 0))
        return fail(args, kUsage, QStringLiteral("--feed must be a positive number (mm/s)"));
    RobotSession session(profile);
    MeasurementRun run(&session);
    // A target outside the workspace is refused before connecting.
    if (const Result r = MeasurementRun::checkTargets(profile, targets); !r)
        return fail(args, kUnreachable, r.message());
    if (int c = connectSession(args, session); c != kOk)
        return c;
    QEventLoop loop;
    int code = kOk;
    QString why;
    QObject::connect(&run, &MeasurementRun::finished, &loop, &QEventLoop::quit);
    QObject::connect(&run, &MeasurementRun::failed, &loop, [&](const QString& w, MeasurementRun::Stop stop) {
        code = stopExit(stop);
        why = w;
        loop.quit();
    });
    if (const Result r = run.start(targets, *feed, truth); !r)
        return fail(args, r.kind() == Failure::OutsideWorkspace ? int(kUnreachable) : int(kRefused), r.message());
    if (run.running())
        loop.exec();
    if (code != kOk)
        return fail(args, code, why);
    for (size_t i = 0; i < run.samples().size(); ++i) {
        PointRow row;
        row.sample = run.samples()[i];
        row.hasMeasured = run.measured()[i];
        rows.push_back(row);
    }
    return kOk;
}

// Saved atomically: a reader sees the old file or the new one, never half of one.
bool writeFile(const QString& path, const QString& text, QString* error) {
    if (const std::string e = saveFileAtomically(path.toStdString(), text.toStdString()); !e.empty()) {
        *error = QString::fromStdString(e);
        return false;
    }
    return true;
}

// ---- commands ----

// --measured FILE: a filled points file.
int measuredRows(const Args& args, const QString& path, std::vector<PointRow>& rows) {
    QString error;
    if (args.value("--port") || args.value("--targets") || args.value("--true-geometry"))
        return fail(args, kUsage,
                    QStringLiteral("--measured reads a points file: no --port, --targets or --true-geometry"));
    const auto read = readPoints(path, &error);
    if (!read)
        return fail(args, kFailed, error);
    rows = *read;
    for (size_t i = 0; i < rows.size(); ++i)
        if (!rows[i].hasMeasured)
            return fail(args, kFailed,
                        QStringLiteral("%1: point %2: no measured position (fill measuredX,Y,Z)").arg(path).arg(i + 1));
    return kOk;
}

// On the robot (--port): the targets (--targets or thesis §7.1's five), the truth (--true-geometry).
int robotRows(const Args& args, const RobotProfile& profile, std::vector<PointRow>& rows) {
    QString error;
    if (!args.value("--port"))
        return fail(args, kUsage,
                    QStringLiteral("give --port P (run on the robot) or --measured FILE (a points file)"));
    std::vector<Eigen::Vector3d> targets = defaultAccuracyTargets();
    if (const auto spec = args.value("--targets")) {
        const auto parsed = parseTargets(*spec, &error);
        if (!parsed)
            return fail(args, kUsage, error);
        targets = *parsed;
    }
    std::optional<RobotProfile> truth;
    if (const auto tg = args.value("--true-geometry")) {
        Error why;
        truth = loadTrueGeometry(tg->toStdString(), profile, &why);
        if (!truth)
            return fail(args, kFailed, QString::fromStdString(why.toString()));
    }
    return runOnRobot(args, profile, targets, truth, rows);
}

// eq. 7.1 alone while measured positions are missing, else the whole report (eq. 7.1 and 7.2).
int printAccuracy(const Args& args, const std::vector<PointRow>& rows) {
    const bool complete = std::all_of(rows.begin(), rows.end(), [](const PointRow& r) { return r.hasMeasured; });
    std::vector<AccuracySample> samples;
    for (const PointRow& r : rows)
        samples.push_back(r.sample);
    if (!complete) {
        // Reached counts only: eq. 7.1 is known, eq. 7.2 needs the measured positions.
        if (args.flag("--json")) {
            QJsonArray arr;
            for (const AccuracySample& s : samples)
                arr.append(QJsonArray{setPointErrorPercent(s.setPointCounts[0], s.reachedCounts[0]),
                                      setPointErrorPercent(s.setPointCounts[1], s.reachedCounts[1]),
                                      setPointErrorPercent(s.setPointCounts[2], s.reachedCounts[2])});
            printJson({{"ok", true}, {"columnErrorPercent", arr}, {"measured", false}});
        } else {
            out(QStringLiteral("eq. 7.1 per-column set-point error (%); measure the positions and run "
                               "'deltactl accuracy --measured FILE' for eq. 7.2:"));
            for (const AccuracySample& s : samples)
                out(QStringLiteral("(%1, %2, %3)  A %4  B %5  C %6")
                        .arg(num(s.target.x(), 1), num(s.target.y(), 1), num(s.target.z(), 1))
                        .arg(num(setPointErrorPercent(s.setPointCounts[0], s.reachedCounts[0])),
                             num(setPointErrorPercent(s.setPointCounts[1], s.reachedCounts[1])),
                             num(setPointErrorPercent(s.setPointCounts[2], s.reachedCounts[2]))));
        }
        return kOk;
    }
    const AccuracyReport report = accuracyReport(samples);
    if (args.flag("--json")) {
        QJsonObject o = reportJson(samples, report);
        o.insert("ok", true);
        printJson(o);
    } else {
        std::fputs(formatAccuracyReport(samples, report).c_str(), stdout);
    }
    return kOk;
}

int runAccuracy(const QStringList& argv) {
    const Args args("accuracy", argv, kValueOptions, kFlags);
    if (!args.parsed())
        return kUsage;
    if (!args.expectPositionals(0, "no positional arguments"))
        return kUsage;
    const auto lp = loadProfile(args);
    if (!lp)
        return kFailed;
    std::vector<PointRow> rows;
    const auto measured = args.value("--measured");
    if (int c = measured ? measuredRows(args, *measured, rows) : robotRows(args, lp->profile, rows); c != kOk)
        return c;
    QString error;
    if (const auto outPath = args.value("--out"))
        if (!writeFile(*outPath, pointsCsv(rows), &error))
            return fail(args, kFailed, error);
    return printAccuracy(args, rows);
}

std::optional<std::array<bool, kCalibParamKinds>> parseFit(const QString& spec, QString* error) {
    std::array<bool, kCalibParamKinds> fit{};
    for (const QString& raw : spec.split(QLatin1Char(','), Qt::SkipEmptyParts)) {
        const QString k = raw.trimmed();
        if (k == QLatin1String("axis")) {
            fit[int(CalibParam::AxisX)] = fit[int(CalibParam::AxisY)] = true;
        } else if (k == QLatin1String("height")) {
            fit[int(CalibParam::Height)] = true;
        } else if (k == QLatin1String("link")) {
            fit[int(CalibParam::Link)] = true;
        } else if (k == QLatin1String("counts")) {
            fit[int(CalibParam::CountsPerMm)] = true;
        } else {
            *error = QStringLiteral("--fit: unknown kind '%1' (axis, height, link, counts)").arg(k);
            return std::nullopt;
        }
    }
    if (std::none_of(fit.begin(), fit.end(), [](bool b) { return b; })) {
        *error = QStringLiteral("--fit: give at least one of axis, height, link, counts");
        return std::nullopt;
    }
    return fit;
}

int runCalibrate(const QStringList& argv) {
    const Args args("calibrate", argv, kValueOptions, kFlags);
    if (!args.parsed())
        return kUsage;
    if (!args.expectPositionals(0, "no positional arguments"))
        return kUsage;
    const auto pointsPath = args.value("--points");
    if (!pointsPath)
        return fail(args, kUsage,
                    QStringLiteral("--points FILE is required (a points file from 'deltactl accuracy --out')"));
    QString error;
    CalibrationOptions options;
    if (const auto spec = args.value("--fit")) {
        const auto fit = parseFit(*spec, &error);
        if (!fit)
            return fail(args, kUsage, error);
        options.fit = *fit;
    }
    const auto lp = loadProfile(args);
    if (!lp)
        return kFailed;
    const auto rows = readPoints(*pointsPath, &error);
    if (!rows)
        return fail(args, kFailed, error);
    std::vector<CalibrationPoint> points;
    for (size_t i = 0; i < rows->size(); ++i) {
        const PointRow& r = (*rows)[i];
        if (!r.hasMeasured)
            return fail(
                args, kFailed,
                QStringLiteral("%1: point %2: no measured position (fill measuredX,Y,Z)").arg(*pointsPath).arg(i + 1));
        points.push_back({r.sample.reachedCounts, r.sample.measured});
    }
    const CalibrationResult result = calibrate(lp->profile, points, options);
    QString savedTo;
    if (result.accepted && args.flag("--save")) {
        savedTo = QString::fromStdString(calibratedProfilePath(lp->path));
        const std::string e = saveProfileFile(result.profile, savedTo.toStdString());
        if (!e.empty())
            return fail(args, kFailed, QString::fromStdString(e));
    }
    if (args.flag("--json")) {
        QJsonArray params;
        for (const ParameterEstimate& e : result.parameters)
            params.append(QJsonObject{{"column", kColumnNames[e.column]},
                                      {"parameter", calibParamName(e.param)},
                                      {"before", e.before},
                                      {"after", e.after},
                                      {"sigma", e.sigma}});
        printJson({{"ok", result.accepted},
                   {"refusal", QString::fromStdString(result.refusal)},
                   {"points", int(points.size())},
                   {"rmsBeforeMm", result.rmsBeforeMm},
                   {"rmsAfterMm", result.rmsAfterMm},
                   {"condition", result.condition},
                   {"iterations", result.iterations},
                   {"parameters", params},
                   {"saved", savedTo},
                   {"exit", result.accepted ? int(kOk) : int(kFitRefused)}});
    } else {
        out(QStringLiteral("%1 points; residual RMS %2 mm before, %3 mm after; condition %4; %5 iterations")
                .arg(points.size())
                .arg(num(result.rmsBeforeMm, 4), num(result.rmsAfterMm, 4))
                .arg(result.condition, 0, 'g', 3)
                .arg(result.iterations));
        for (const ParameterEstimate& e : result.parameters)
            out(QStringLiteral("  %1 %2  %3 -> %4 ± %5")
                    .arg(QString::fromLatin1(kColumnNames[e.column]),
                         QString::fromLatin1(calibParamName(e.param)).leftJustified(12))
                    .arg(num(e.before, 4), num(e.after, 4), num(e.sigma, 4)));
        if (!result.accepted)
            err(QStringLiteral("deltactl calibrate: refused: %1").arg(QString::fromStdString(result.refusal)));
        else if (!savedTo.isEmpty())
            out(QStringLiteral("saved %1").arg(savedTo));
        else
            out(QStringLiteral("accepted (not saved: add --save to write %1)")
                    .arg(QString::fromStdString(calibratedProfilePath(lp->path))));
    }
    return result.accepted ? int(kOk) : int(kFitRefused);
}

int runPlan(const QStringList& argv) {
    const Args args("calibration-plan", argv, kValueOptions, kFlags);
    if (!args.parsed())
        return kUsage;
    if (!args.expectPositionals(0, "no positional arguments"))
        return kUsage;
    MeasurementPlanOptions options;
    if (args.value("--count")) {
        const auto n = args.numberOption("--count");
        if (!n)
            return kUsage;
        if (!(*n >= 1 && *n <= 100 && std::floor(*n) == *n))
            return fail(args, kUsage, QStringLiteral("--count must be a whole number 1..100"));
        options.count = int(*n);
    }
    const auto lp = loadProfile(args);
    if (!lp)
        return kFailed;
    const std::vector<Eigen::Vector3d> plan = measurementPlan(lp->profile, options);
    if (plan.empty())
        return fail(args, kUnreachable, QStringLiteral("no point of the workspace keeps the margin"));
    QStringList items;
    QJsonArray arr;
    for (const Eigen::Vector3d& p : plan) {
        items << QStringLiteral("%1,%2,%3").arg(num(p.x(), 1), num(p.y(), 1), num(p.z(), 1));
        arr.append(QJsonArray{p.x(), p.y(), p.z()});
    }
    if (args.flag("--json"))
        printJson({{"ok", true}, {"targets", arr}});
    else
        out(items.join(QLatin1Char(';')));
    return kOk;
}

const QString kCommon =
    QStringLiteral("Options: --profile FILE, --json. On the robot: --port sim|PATH, --baud B, --feed MM_PER_S (20).\n"
                   "Points file (CSV): ") +
    kPointsHeader +
    QStringLiteral(
        "; measured columns may be empty until filled in.\n"
        "Exit codes: 0 done, 1 failed (file, device error), 2 bad arguments, 3 a target outside the workspace,\n"
        "4 no connection, 5 refused by the robot, 6 link lost, 7 fit refused (nothing saved). docs/calibration.md.");

} // namespace

void registerCalibrationCommands(Registry& r) {
    const QString g = QStringLiteral("Calibration");
    r.add({"calibration-plan", g, "calibration-plan [--count N]",
           "well-spread measurement targets inside the workspace (x,y,z;... for --targets)",
           "Grid candidates that stay reachable 8 mm around, then farthest-point sampling (default 15).\n" + kCommon,
           runPlan});
    r.add(
        {"accuracy", g,
         "accuracy --port P [--targets FILE|x,y,z;...] [--true-geometry FILE] [--out FILE] | accuracy --measured FILE",
         "thesis §7.1 accuracy test: eq. 7.1 per column, eq. 7.2 mean square per axis",
         "On the robot: homes if needed, moves to each target (default: the five of thesis §7.1), reads the\n"
         "counts (M114) and writes a points file with --out. --true-geometry FILE (a deltasim --dump-params\n"
         "file) fills the measured position with the plant's true one. --measured FILE reports from a filled\n"
         "points file.\n" +
             kCommon,
         runAccuracy});
    r.add({"calibrate", g, "calibrate --points FILE [--fit axis,height,link,counts] [--save]",
           "Levenberg–Marquardt fit of the geometry to measured points; RMS before/after, σ per parameter",
           "--fit picks the kinds (default axis,height,link). Refused when worse, ill-conditioned or invalid\n"
           "(exit 7). --save writes <profile>.calibrated.json beside the profile.\n" +
               kCommon,
           runCalibrate});
}

} // namespace delta::cli
