// deltactl's kinematics commands: ik (position → drops and counts), fk (counts or drops → position), workspace (volume,
// XY region).
#include "app/deltactl/cli.h"

#include "core/base/number_format.h"
#include "core/kinematics/kinematics.h"
#include "core/kinematics/workspace.h"

#include <QJsonArray>

#include <cmath>
#include <optional>

namespace delta::cli {

namespace {

const QStringList kValueOptions = {"--profile"};
const QStringList kFlags = {"--json"};

QString columnName(int i) {
    return i >= 0 && i < kColumnCount ? QString(kColumnNames[i]) : QString();
}

QJsonValue columnJson(int i) {
    return i >= 0 ? QJsonValue(columnName(i)) : QJsonValue(QJsonValue::Null);
}

QJsonObject pointJson(const Eigen::Vector3d& p) {
    return {{"xMm", p.x()}, {"yMm", p.y()}, {"zMm", p.z()}};
}

// Up to three decimals, trailing zeros dropped: "(0, 12.5, 100) mm".
QString shortNum(double v) {
    return QString::fromStdString(formatNumber(v, 3));
}

QString pointText(const Eigen::Vector3d& p) {
    return QString("(%1, %2, %3) mm").arg(shortNum(p.x()), shortNum(p.y()), shortNum(p.z()));
}

double tiltDeg(const ColumnProfile& c, const Eigen::Vector3d& p) {
    const double r = std::hypot(p.x() + c.effectorOffsetXMm - c.axisXMm, p.y() + c.effectorOffsetYMm - c.axisYMm);
    return std::asin(std::min(1.0, r / c.linkMm)) * 180.0 / 3.141592653589793;
}

QString profileLine(const LoadedProfile& lp) {
    return QString("Profile: %1 (%2)").arg(QString::fromStdString(lp.profile.name), QString::fromStdString(lp.path));
}

// A table of the three columns: drop, counts, link tilt, drop rate per mm/s of effector Z.
void printColumns(const Kinematics& k, const Eigen::Vector3d& p, const Drops& drops) {
    out("  column   drop (mm)    counts   link tilt");
    for (int i = 0; i < kColumnCount; ++i) {
        const ColumnProfile& c = k.profile().columns[size_t(i)];
        out(QString("  %1      %2  %3  %4°")
                .arg(columnName(i))
                .arg(num(drops[i]), 10)
                .arg(QString::number(std::llround(drops[i] * c.countsPerMm)), 8)
                .arg(num(tiltDeg(c, p), 1), 9));
    }
}

int runIk(const QStringList& argv) {
    const Args args("ik", argv, kValueOptions, kFlags);
    if (!args.parsed())
        return kUsage;
    if (!args.expectPositionals(3, "three numbers X Y Z (mm)"))
        return kUsage;
    const auto x = args.number(0, "X"), y = args.number(1, "Y"), z = args.number(2, "Z");
    if (!x || !y || !z)
        return kUsage;
    const auto lp = loadProfile(args);
    if (!lp)
        return kFailed;
    const Kinematics k(lp->profile);
    const Eigen::Vector3d p(*x, *y, *z);
    const ReachCheck r = k.check(p);
    const auto counts = k.inverseCounts(p);
    if (args.flag("--json")) {
        QJsonObject o{{"command", "ik"},
                      {"profile", QString::fromStdString(lp->path)},
                      {"target", pointJson(p)},
                      {"reachable", r.ok()},
                      {"reason", portable::reachName(r.reach)},
                      {"column", columnJson(r.column)},
                      {"message", QString::fromStdString(r.message)}};
        if (counts) {
            o["dropsMm"] = QJsonArray{r.drops[0], r.drops[1], r.drops[2]};
            o["counts"] = QJsonArray{(*counts)[0], (*counts)[1], (*counts)[2]};
        }
        const double cond = k.conditionNumber(p);
        o["jacobianCondition"] = std::isfinite(cond) ? QJsonValue(cond) : QJsonValue(QJsonValue::Null);
        printJson(o);
        return r.ok() ? kOk : kUnreachable;
    }
    out(profileLine(*lp));
    if (!counts) {
        out(QString("Target %1: not reachable: %2").arg(pointText(p), QString::fromStdString(r.message)));
        return kUnreachable;
    }
    out(QString("Target %1: %2").arg(pointText(p), r.ok() ? "reachable" : "outside the limits"));
    printColumns(k, p, r.drops);
    if (!r.ok()) {
        out("Refused: " + QString::fromStdString(r.message));
        return kUnreachable;
    }
    out(QString("Jacobian condition number: %1 (1 is best; large near a singularity)")
            .arg(num(k.conditionNumber(p), 2)));
    return kOk;
}

int runFk(const QStringList& argv) {
    const Args args("fk", argv, kValueOptions, {"--json", "--mm"});
    if (!args.parsed())
        return kUsage;
    const bool mm = args.flag("--mm");
    if (!args.expectPositionals(3, mm ? "three drops A B C (mm)" : "three encoder counts A B C"))
        return kUsage;
    const auto lp = loadProfile(args);
    Drops drops;
    EncoderCounts counts{};
    for (int i = 0; i < kColumnCount; ++i) {
        const auto v = args.number(i, columnName(i));
        if (!v)
            return kUsage;
        if (!mm) {
            if (*v != std::floor(*v) || std::abs(*v) > 2147483647.0) {
                err(QString("deltactl fk: '%1' is not a whole encoder count (argument %2; use --mm for drops in mm)")
                        .arg(args.positionals()[i], columnName(i)));
                return kUsage;
            }
            counts[size_t(i)] = std::int32_t(*v);
        }
        drops[i] = *v;
    }
    if (!lp)
        return kFailed;
    const Kinematics k(lp->profile);
    if (!mm)
        drops = k.countsToDrops(counts);
    const auto p = k.forward(drops);
    const std::optional<ReachCheck> r = p ? std::optional<ReachCheck>(k.check(*p)) : std::nullopt;
    if (args.flag("--json")) {
        QJsonObject o{{"command", "fk"},
                      {"profile", QString::fromStdString(lp->path)},
                      {"dropsMm", QJsonArray{drops[0], drops[1], drops[2]}},
                      {"solved", bool(p)}};
        if (!mm)
            o["counts"] = QJsonArray{counts[0], counts[1], counts[2]};
        if (p) {
            o["position"] = pointJson(*p);
            o["reachable"] = r->ok();
            o["reason"] = portable::reachName(r->reach);
            o["column"] = columnJson(r->column);
            o["message"] = QString::fromStdString(r->message);
        }
        printJson(o);
        return p && r->ok() ? kOk : kUnreachable;
    }
    out(profileLine(*lp));
    QString given = mm ? QString("Drops A %1, B %2, C %3 mm").arg(num(drops[0]), num(drops[1]), num(drops[2]))
                       : QString("Counts A %1, B %2, C %3 (drops %4, %5, %6 mm)")
                             .arg(counts[0])
                             .arg(counts[1])
                             .arg(counts[2])
                             .arg(num(drops[0]), num(drops[1]), num(drops[2]));
    out(given);
    if (!p) {
        out("No position: the three links cannot meet with these runner positions.");
        return kUnreachable;
    }
    out(QString("Effector at %1").arg(pointText(*p)));
    if (!r->ok()) {
        out("Outside the limits: " + QString::fromStdString(r->message));
        return kUnreachable;
    }
    out("Within every limit of the profile.");
    return kOk;
}

// workspace's options: the grid resolution (2 mm unless --resolution) and the slice's height (--z).
struct WorkspaceOptions {
    double resolutionMm = 2.0;
    std::optional<double> zMm;
};

std::optional<WorkspaceOptions> parseWorkspaceOptions(const Args& args) {
    WorkspaceOptions o;
    if (args.value("--resolution")) {
        const auto r = args.numberOption("--resolution");
        if (!r)
            return std::nullopt;
        if (!(*r >= 0.25 && *r <= 50)) {
            err(QString("deltactl workspace: --resolution %1 mm is outside 0.25 to 50 mm").arg(num(*r, 2)));
            return std::nullopt;
        }
        o.resolutionMm = *r;
    }
    if (args.value("--z")) {
        o.zMm = args.numberOption("--z");
        if (!o.zMm)
            return std::nullopt;
    }
    return o;
}

QJsonObject sliceJson(const XYRegion& region, double z, bool vertices) {
    QJsonObject slice{{"zMm", z},
                      {"areaMm2", region.areaMm2},
                      {"polygonCount", int(region.polygons.size())},
                      {"vertexCount", qint64(region.vertexCount())}};
    if (!region.empty()) {
        slice["boundsMinMm"] = QJsonArray{region.boundsMin.x(), region.boundsMin.y()};
        slice["boundsMaxMm"] = QJsonArray{region.boundsMax.x(), region.boundsMax.y()};
    }
    if (vertices) {
        QJsonArray polys;
        for (const Polygon& poly : region.polygons) {
            QJsonArray vs;
            for (const Eigen::Vector2d& v : poly.vertices)
                vs.append(QJsonArray{v.x(), v.y()});
            polys.append(vs);
        }
        slice["polygons"] = polys;
    }
    return slice;
}

void printSlice(const XYRegion& region, bool vertices) {
    out(QString("  area %1 cm² (%2 mm²)").arg(num(region.areaMm2 / 100.0, 1), num(region.areaMm2, 0)));
    out(QString("  X %1 to %2 mm, Y %3 to %4 mm")
            .arg(num(region.boundsMin.x(), 1), num(region.boundsMax.x(), 1), num(region.boundsMin.y(), 1),
                 num(region.boundsMax.y(), 1)));
    out(QString("  %1 polygon%2, %3 vertices (boundary traced at %4 mm)")
            .arg(region.polygons.size())
            .arg(region.polygons.size() == 1 ? "" : "s")
            .arg(region.vertexCount())
            .arg(num(region.resolutionMm, 2)));
    if (!vertices)
        return;
    for (size_t i = 0; i < region.polygons.size(); ++i) {
        out(QString("  polygon %1 (%2):").arg(i + 1).arg(region.polygons[i].signedAreaMm2() > 0 ? "outer" : "hole"));
        for (const Eigen::Vector2d& v : region.polygons[i].vertices)
            out(QString("    %1 %2").arg(num(v.x()), num(v.y())));
    }
}

// The reachable volume, and the XY region at one height (--z, or the middle of the Z range above the
// bed centre). An empty region at a height the user chose is exit 3, in text and JSON alike.
int runWorkspace(const QStringList& argv) {
    const Args args("workspace", argv, {"--profile", "--z", "--resolution"}, {"--json", "--vertices"});
    if (!args.parsed())
        return kUsage;
    if (!args.expectPositionals(0, "no arguments besides options"))
        return kUsage;
    const auto opt = parseWorkspaceOptions(args);
    if (!opt)
        return kUsage;
    const auto lp = loadProfile(args);
    if (!lp)
        return kFailed;
    const Workspace ws = computeWorkspace(lp->profile, opt->resolutionMm, WorkspaceParts::VolumeOnly);
    double z = 0;
    QString zWhy;
    if (opt->zMm) {
        z = *opt->zMm;
    } else if (const auto zi = reachableZ(lp->profile, 0, 0)) {
        z = std::round(0.5 * (zi->lowMm + zi->highMm));
        zWhy = " (middle of the Z range above the centre; choose with --z)";
    }
    const XYRegion region = workspaceSlice(lp->profile, z, std::min(opt->resolutionMm, 1.0));
    const int code = region.empty() && opt->zMm ? int(kUnreachable) : int(kOk);
    if (args.flag("--json")) {
        printJson({{"command", "workspace"},
                   {"profile", QString::fromStdString(lp->path)},
                   {"resolutionMm", opt->resolutionMm},
                   {"volumeMm3", ws.volumeMm3},
                   {"boundsMinMm", QJsonArray{ws.boundsMin.x(), ws.boundsMin.y(), ws.boundsMin.z()}},
                   {"boundsMaxMm", QJsonArray{ws.boundsMax.x(), ws.boundsMax.y(), ws.boundsMax.z()}},
                   {"xyRegion", sliceJson(region, z, args.flag("--vertices"))}});
        return code;
    }
    out(profileLine(*lp));
    out(QString("Reachable volume: %1 cm³ (%2 mm³, grid %3 mm)")
            .arg(num(ws.volumeMm3 / 1000.0, 1), QString::number(std::llround(ws.volumeMm3)),
                 num(opt->resolutionMm, 2)));
    out(QString("  X %1 to %2 mm, Y %3 to %4 mm, Z %5 to %6 mm")
            .arg(num(ws.boundsMin.x(), 1), num(ws.boundsMax.x(), 1), num(ws.boundsMin.y(), 1), num(ws.boundsMax.y(), 1),
                 num(ws.boundsMin.z(), 1), num(ws.boundsMax.z(), 1)));
    out(QString("XY region at Z %1 mm%2:").arg(num(z, 1), zWhy));
    if (region.empty())
        out("  empty: no point at this height is reachable");
    else
        printSlice(region, args.flag("--vertices"));
    return code;
}

} // namespace

void registerKinematicsCommands(Registry& registry) {
    registry.add({"ik", "Kinematics", "ik X Y Z [--profile FILE] [--json]",
                  "runner drops and encoder counts for an effector position (mm)",
                  "Inverse kinematics (thesis eq. 5.8-5.10): the drop of each runner below the top platform and\n"
                  "its encoder count (drop x counts per mm), checked against every limit of the profile.\n"
                  "Exit code 3 when the position is outside the workspace.",
                  runIk});
    registry.add({"fk", "Kinematics", "fk A B C [--mm] [--profile FILE] [--json]",
                  "effector position from encoder counts (or drops with --mm)",
                  "Forward kinematics by trilateration: the effector position for the three runner positions,\n"
                  "given as encoder counts (default) or as drops below the top platform in mm (--mm).\n"
                  "Exit code 3 when the links cannot meet or the position is outside the limits.",
                  runFk});
    registry.add({"workspace", "Kinematics",
                  "workspace [--z Z] [--resolution MM] [--vertices] [--profile FILE] [--json]",
                  "reachable volume and the XY region at a height",
                  "The reachable volume (thesis Fig. 7.8) on a grid of --resolution mm (default 2), and the\n"
                  "effective XY region at height --z (thesis Fig. 7.9): its area, bounding box and boundary\n"
                  "polygons (--vertices prints them).",
                  runWorkspace});
}

} // namespace delta::cli
