// The context every deltactl device command runs in: connecting, bounded waits, stopping a motion past its bound,
// exit codes and positions (device_context.h).
#include "app/deltactl/device_context.h"

#include "device/line_protocol.h"

#include <QJsonArray>

namespace delta::cli {

using namespace delta::device;

const QStringList kDeviceValueOptions = {"--profile",          "--port",  "--baud",    "--feed",   "--out",
                                         "--decimation",       "--relay", "--hyst",    "--cycles", "--timeout",
                                         "--printable-radius", "--trace", "--trace-hz"};
const QStringList kDeviceFlags = {"--json",    "--apply",   "--runner",         "--resume",
                                  "--restart", "--no-home", "--resume-on-pause"};

const QString kDeviceHelp =
    QStringLiteral("Options: --port sim|PATH (default sim: the in-process simulated robot, fresh each run; a deltasim\n"
                   "pty, e.g. /tmp/deltasim-1, keeps its state between commands), --baud B (115200), --profile FILE\n"
                   "(or robot: the connected Marlin delta's own geometry, --printable-radius MM), --json. Exit codes: "
                   "0 done, 1 failed, 2 bad arguments, 3 outside the workspace (nothing sent),\n"
                   "4 no connection (port, permission, no answer), 5 refused by the robot (state, alarm, not homed),\n"
                   "6 link lost.");

Context::~Context() {
    if (!session)
        return;
    if (const Result r = session->disconnectFromRobot(); !r)
        err(QStringLiteral("deltactl %1: %2").arg(command, r.message()));
}

int Context::fail(int code, const QString& why) const {
    if (json)
        printJson({{"ok", false}, {"error", why}, {"exit", code}});
    else
        err(QStringLiteral("deltactl %1: %2").arg(command, why));
    return code;
}

int Context::report(QJsonObject object, const QString& text) const {
    if (json) {
        object.insert(QStringLiteral("ok"), true);
        printJson(object);
    } else {
        out(text);
    }
    return kOk;
}

// Parses the shared options, loads the profile and connects. Returns an exit code != kOk on failure.
int open(Context& ctx, const Args& args) {
    ctx.json = args.flag("--json");
    ctx.command = args.command();
    // --profile robot: connected on the built-in profile, replaced by the robot's own before any command runs.
    const bool robotProfile = args.value("--profile") == QStringLiteral("robot");
    const auto lp = robotProfile ? std::optional<LoadedProfile>(LoadedProfile{RobotProfile::thesisPrototype(), "robot"})
                                 : loadProfile(args);
    if (!lp)
        return kFailed;
    ctx.session = std::make_unique<RobotSession>(lp->profile);
    const QString port = args.value("--port").value_or(QStringLiteral("sim"));
    bool ok = true;
    const int baud = args.value("--baud").value_or(QStringLiteral("115200")).toInt(&ok);
    if (!ok || baud <= 0)
        return ctx.fail(kUsage, QStringLiteral("--baud must be a positive number"));
    Waiter w(10000);
    QObject::connect(ctx.session.get(), &RobotSession::connected, w.scope(), [&] { w.done(kOk); });
    QObject::connect(ctx.session.get(), &RobotSession::connectionFailed, w.scope(),
                     [&](const QString& why) { w.done(kNoConnection, why); });
    if (const Result r = ctx.session->connectTo(port, baud); !r)
        return ctx.fail(kNoConnection, r.message());
    if (w.wait() != kOk)
        return ctx.fail(kNoConnection, w.message().isEmpty() ? QStringLiteral("no answer") : w.message());
    // Let the session's first queries (position, switches) come back.
    Waiter settle(3000);
    if (!ctx.session->protocol()->isIdle()) {
        QObject::connect(ctx.session->protocol(), &LineProtocol::drained, settle.scope(), [&] { settle.done(kOk); });
        settle.wait();
    }
    return robotProfile ? useRobotProfile(ctx, args) : int(kOk);
}

namespace {

// A motion past its bound is stopped: the jog cancel (byte 0x85, the firmware's quick stop: motion
// ended, queue flushed) while jogging, else the quick stop; then up to kStopConfirmMs for the robot
// to report idle. Returns what deltactl did, for the message.
constexpr int kStopConfirmMs = 10000;
QString stopOverrun(Context& ctx) {
    RobotSession* s = ctx.session.get();
    const bool jogging = s->state() == RobotState::Jogging;
    const QString how = jogging ? QStringLiteral("jog cancel") : QStringLiteral("quick stop");
    if (const Result r = jogging ? s->jogStop() : s->quickStop(); !r)
        return QStringLiteral("could not stop it (%1); deltactl status shows where it is").arg(r.message());
    Waiter w(kStopConfirmMs);
    QObject::connect(s, &RobotSession::stateChanged, w.scope(), [&](RobotState st) {
        if (st == RobotState::Idle || st == RobotState::Alarm)
            w.done(kOk);
    });
    QObject::connect(s, &RobotSession::disconnected, w.scope(), [&](const QString&) { w.done(kLinkLost); });
    if (s->state() != RobotState::Idle)
        w.wait();
    if (s->state() == RobotState::Idle)
        return QStringLiteral("stopped it (%1); %2").arg(how, positionText(*s));
    if (s->state() == RobotState::Disconnected)
        return QStringLiteral("sent the stop (%1), but the link was lost before the robot reported idle: it may "
                              "still be moving")
            .arg(how);
    return QStringLiteral("sent the stop (%1), but the robot did not report idle within %2 s: it may still be moving; "
                          "deltactl status shows where it is")
        .arg(how)
        .arg(kStopConfirmMs / 1000);
}

} // namespace

MotionBound plannedMotion(const QString& what, double plannedS) {
    return {what, kMotionMarginMs + int(2000.0 * plannedS),
            QStringLiteral("planned %1 s: twice that and %2 s").arg(num(plannedS, 1)).arg(kMotionMarginMs / 1000)};
}

int waitOrStop(Context& ctx, Waiter& w) {
    const int code = w.wait();
    if (code == kOk)
        return kOk;
    const RobotState st = ctx.session->state();
    if (w.timedOut() && (st == RobotState::Jogging || st == RobotState::Homing))
        return ctx.fail(code, w.message() + QStringLiteral("; ") + stopOverrun(ctx));
    return ctx.fail(code, w.message());
}

int waitIdle(Context& ctx, const MotionBound& bound) {
    Waiter w(
        bound.ms,
        QStringLiteral("%1 did not finish within %2 s (%3)").arg(bound.what, num(bound.ms / 1000.0, 1), bound.planned));
    RobotSession* s = ctx.session.get();
    QString failure;
    QObject::connect(s, &RobotSession::commandFailed, w.scope(),
                     [&](const QString& c, const QString& why) { failure = QStringLiteral("%1: %2").arg(c, why); });
    QObject::connect(s, &RobotSession::stateChanged, w.scope(), [&](RobotState st) {
        if (st == RobotState::Idle)
            w.done(failure.isEmpty() ? int(kOk) : kRefused, failure);
    });
    QObject::connect(s, &RobotSession::alarmRaised, w.scope(),
                     [&](const AlarmInfo& a) { w.done(kRefused, "alarm " + a.code + ": " + a.text); });
    QObject::connect(s, &RobotSession::disconnected, w.scope(), [&](const QString& why) { w.done(kLinkLost, why); });
    if (s->settled())
        return failure.isEmpty() ? int(kOk) : kRefused;
    return waitOrStop(ctx, w);
}

QJsonObject positionJson(const RobotSession& s) {
    const RobotPosition& p = s.position();
    const bool xyz = s.positionKnown();
    return {{"known", xyz},
            {"xMm", xyz ? QJsonValue(p.xMm) : QJsonValue()},
            {"yMm", xyz ? QJsonValue(p.yMm) : QJsonValue()},
            {"zMm", xyz ? QJsonValue(p.zMm) : QJsonValue()},
            {"counts", s.countsKnown() ? QJsonValue(QJsonArray{p.counts[0], p.counts[1], p.counts[2]}) : QJsonValue()}};
}

QString positionText(const RobotSession& s) {
    const RobotPosition& p = s.position();
    const QString xyz = s.positionKnown()
                            ? QStringLiteral("position (%1, %2, %3) mm").arg(num(p.xMm), num(p.yMm), num(p.zMm))
                            : QStringLiteral("position unknown (not homed)");
    if (!s.countsKnown())
        return xyz + QStringLiteral(", counts not reported");
    return xyz + QStringLiteral(", counts A %1 B %2 C %3").arg(p.counts[0]).arg(p.counts[1]).arg(p.counts[2]);
}

int printPosition(Context& ctx) {
    return ctx.report({{"state", robotStateName(ctx.session->state())}, {"position", positionJson(*ctx.session)}},
                      positionText(*ctx.session));
}

int refusalExit(const Result& r) {
    switch (r.kind()) {
    case Failure::OutsideWorkspace:
        return kUnreachable;
    case Failure::BadArgument:
        return kUsage;
    default:
        return kRefused;
    }
}

int refusedOr(Context& ctx, const Result& r, int ifOk) {
    if (!r)
        return ctx.fail(refusalExit(r), r.message());
    return ifOk;
}

int finishMotion(Context& ctx, const Result& sent, const MotionBound& bound) {
    if (int c = refusedOr(ctx, sent, kOk); c != kOk)
        return c;
    if (int c = waitIdle(ctx, bound); c != kOk)
        return c;
    return printPosition(ctx);
}

} // namespace delta::cli
