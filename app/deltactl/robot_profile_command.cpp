// The connected robot's own geometry in deltactl: `--profile robot` on every device command (moves, jogs and jobs are
// checked against what the firmware reports, not against a file) and `deltactl robot-profile` (shows it, saves it).
#include "app/deltactl/device_context.h"

#include "device/robot_geometry.h"

#include <QJsonArray>

namespace delta::cli {

using namespace delta::device;

namespace {

// Reads the firmware's M503 and builds its geometry; prints why and returns the exit code when it cannot.
int readRobotGeometry(Context& ctx, const Args& args, RobotGeometry& out) {
    MarlinAssumptions assumptions;
    if (args.value("--printable-radius")) {
        const std::optional<double> r = args.numberOption("--printable-radius");
        if (!r)
            return kUsage;
        if (!(*r > 0))
            return ctx.fail(kUsage, QStringLiteral("--printable-radius must be positive, got %1").arg(*r));
        assumptions.printableRadiusMm = *r;
    }
    RobotSession* s = ctx.session.get();
    if (const std::optional<QStringList>& atConnect = s->settingsAtConnect()) { // read when connecting
        out = robotGeometryFromReport(s->firmware().firmwareName, *atConnect, assumptions);
        if (!out.profile)
            return ctx.fail(kFailed, QStringLiteral("no profile from the robot: %1").arg(out.why));
        return kOk;
    }
    Waiter w(10000, QStringLiteral("the firmware did not answer M503 (its settings) within 10 s"));
    QStringList lines;
    QObject::connect(s, &RobotSession::commandFailed, w.scope(),
                     [&](const QString& c, const QString& why) { w.done(kRefused, c + ": " + why); });
    QObject::connect(s, &RobotSession::settingsReported, w.scope(), [&](const QStringList& l) {
        lines = l;
        w.done(kOk);
    });
    if (const Result q = s->requestSettings(); !q)
        return refusedOr(ctx, q, kRefused);
    if (int c = w.wait(); c != kOk)
        return ctx.fail(c, w.message());
    out = robotGeometryFromReport(s->firmware().firmwareName, lines, assumptions);
    if (!out.profile)
        return ctx.fail(kFailed, QStringLiteral("no profile from the robot: %1").arg(out.why));
    return kOk;
}

QJsonObject geometryJson(const RobotGeometry& g) {
    const MarlinDelta& d = *g.reported;
    auto arr = [](const std::array<double, 3>& v) { return QJsonArray{v[0], v[1], v[2]}; };
    return {{"rodMm", d.rodMm},
            {"radiusMm", d.radiusMm},
            {"heightMm", d.heightMm},
            {"towerAngleTrimDeg", arr(d.angleTrimDeg)},
            {"rodTrimMm", arr(d.rodTrimMm)},
            {"endstopAdjMm", arr(d.endstopAdjMm)},
            {"stepsPerMm", arr(d.stepsPerMm)},
            {"printableRadiusMm", g.printableRadiusMm},
            {"printableRadiusAssumed", g.printableRadiusAssumed}};
}

int runRobotProfile(const QStringList& argv) {
    const Args args("robot-profile", argv, kDeviceValueOptions + QStringList{"--save"}, kDeviceFlags);
    if (!args.parsed() || !args.expectPositionals(0, QStringLiteral("no arguments")))
        return kUsage;
    if (args.value("--profile")) {
        err(QStringLiteral("deltactl robot-profile: --profile is not taken: the profile is the robot's"));
        return kUsage;
    }
    Context ctx;
    if (int c = open(ctx, args); c != kOk)
        return c;
    RobotGeometry g;
    if (int c = readRobotGeometry(ctx, args, g); c != kOk)
        return c;
    QString saved;
    if (const std::optional<QString> path = args.value("--save")) {
        const std::string e = saveProfileFile(*g.profile, path->toStdString());
        if (!e.empty())
            return ctx.fail(kFailed, QStringLiteral("cannot save the profile: %1").arg(QString::fromStdString(e)));
        saved = *path;
    }
    QJsonObject json{{"firmware", ctx.session->firmware().firmwareName},
                     {"geometry", geometryJson(g)},
                     {"profileName", QString::fromStdString(g.profile->name)}};
    if (!saved.isEmpty())
        json.insert("saved", saved);
    return ctx.report(json, g.summary() + (saved.isEmpty() ? QString() : QStringLiteral("\nsaved to ") + saved));
}

} // namespace

int useRobotProfile(Context& ctx, const Args& args) {
    RobotGeometry g;
    if (int c = readRobotGeometry(ctx, args, g); c != kOk)
        return c;
    ctx.session->setProfile(*g.profile);
    if (!ctx.json)
        err(QStringLiteral("deltactl %1: using the robot's own geometry: %2").arg(ctx.command, g.summary()));
    return kOk;
}

void registerRobotProfileCommand(Registry& registry) {
    registry.add(
        {"robot-profile", "Device", "robot-profile [--save FILE] [--printable-radius MM] [--port P] [--json]",
         "the connected robot's geometry as its firmware reports it (a Marlin delta's M665/M666/M92)",
         QStringLiteral("Reads M503 and builds the profile of the connected robot: a stock Marlin delta's\n"
                        "M665 (rods, radius, height, tower and rod trims), M666 (endstop adjustments) and M92\n"
                        "(steps per mm). Marlin does not report its printable radius: (sqrt(3) - 1) x radius is\n"
                        "assumed unless --printable-radius is given. --save FILE writes it as a profile file.\n"
                        "Every device command takes --profile robot to check its motion against it.\n") +
             kDeviceHelp,
         runRobotProfile});
}

} // namespace delta::cli
