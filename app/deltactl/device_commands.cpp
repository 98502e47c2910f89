// deltactl's device commands: ports, status, home, jog, move, clear-alarm, grip, settings — over a RobotSession on
// --port sim|PATH (device_context.h); run and pid are in run_command.cpp and pid_command.cpp.
#include "app/deltactl/cli.h"
#include "app/deltactl/device_context.h"

#include "core/portable/protocol.h"
#include "device/line_protocol.h"
#include "device/port_discovery.h"
#include "device/robot_session.h"

#include <QJsonArray>

#include <cmath>

namespace delta::cli {

namespace {

using namespace delta::device;

// ---- commands ----

int runPorts(const QStringList& argv) {
    const Args args("ports", argv, kDeviceValueOptions, kDeviceFlags);
    if (!args.parsed())
        return kUsage;
    const QList<PortInfo> ports = discoverPorts();
    if (args.flag("--json")) {
        QJsonArray a;
        for (const PortInfo& p : ports)
            a.append(QJsonObject{
                {"id", p.id}, {"kind", portKindName(p.kind)}, {"label", p.label}, {"description", p.description}});
        printJson({{"ok", true}, {"ports", a}});
        return kOk;
    }
    for (const PortInfo& p : ports)
        out(QStringLiteral("%1\t%2\t%3%4")
                .arg(p.id, QLatin1String(portKindName(p.kind)), p.label,
                     p.description.isEmpty() ? QString() : QStringLiteral(" (%1)").arg(p.description)));
    return kOk;
}

int runStatus(const QStringList& argv) {
    const Args args("status", argv, kDeviceValueOptions, kDeviceFlags);
    if (!args.parsed())
        return kUsage;
    Context ctx;
    if (int c = open(ctx, args); c != kOk)
        return c;
    SwitchStates sw; // unknown until the firmware reports them
    Waiter w(3000);
    QObject::connect(ctx.session.get(), &RobotSession::switchesChanged, w.scope(), [&](const SwitchStates& s) {
        sw = s;
        w.done(kOk);
    });
    ctx.session->requestSwitches();
    w.wait();
    const FirmwareInfo& f = ctx.session->firmware();
    const AlarmInfo& alarm = ctx.session->alarm();
    const auto homedJson = [](Homed h) { return h == Homed::Unknown ? QJsonValue() : QJsonValue(h == Homed::Yes); };
    if (ctx.json) {
        printJson(
            {{"ok", true},
             {"firmware", f.firmwareName},
             {"dialect", ctx.session->dialect().name()},
             {"protocolVersion", f.protocolVersion.isEmpty() ? QJsonValue() : QJsonValue(f.protocolVersion)},
             {"crcFraming", ctx.session->protocol()->crcActive()},
             {"capabilities", QJsonArray::fromStringList(f.capabilities)},
             {"state", robotStateName(ctx.session->state())},
             {"alarm", alarm.code.isEmpty() ? QJsonValue()
                                            : QJsonValue(QJsonObject{{"code", alarm.code}, {"text", alarm.text}})},
             {"homed", homedJson(ctx.session->homed())},
             {"position", positionJson(*ctx.session)},
             {"switches",
              sw.known ? QJsonValue(QJsonArray{sw.triggered[0], sw.triggered[1], sw.triggered[2]}) : QJsonValue()}});
        return kOk;
    }
    out(QStringLiteral("firmware: %1 (dialect %2, protocol %3, %4 framing)")
            .arg(f.firmwareName.isEmpty() ? QStringLiteral("unknown") : f.firmwareName, ctx.session->dialect().name(),
                 f.protocolVersion.isEmpty() ? QStringLiteral("not reported") : f.protocolVersion)
            .arg(ctx.session->protocol()->crcActive() ? QStringLiteral("CRC-16") : QStringLiteral("plain")));
    QString state = QLatin1String(robotStateName(ctx.session->state()));
    if (!alarm.code.isEmpty())
        state += QStringLiteral(" (%1: %2; deltactl clear-alarm, then home)").arg(alarm.code, alarm.text);
    else if (ctx.session->homed() == Homed::No)
        state += QStringLiteral(" (not homed)");
    out(QStringLiteral("state: %1").arg(state));
    printPosition(ctx);
    if (sw.known)
        out(QStringLiteral("switches: A %1, B %2, C %3")
                .arg(sw.triggered[0] ? "pressed" : "open", sw.triggered[1] ? "pressed" : "open",
                     sw.triggered[2] ? "pressed" : "open"));
    else
        out(QStringLiteral("switches: not reported (no M119 answer within 3 s)"));
    return kOk;
}

int runHome(const QStringList& argv) {
    const Args args("home", argv, kDeviceValueOptions, kDeviceFlags);
    if (!args.parsed())
        return kUsage;
    Context ctx;
    if (int c = open(ctx, args); c != kOk)
        return c;
    // The firmware ends a homing that takes longer than its own limit itself, with a HOMING alarm
    // naming the column; this side waits that long and kMotionMarginMs more.
    const int limitMs = int(portable::protocol::kHomingLimitMs);
    return finishMotion(ctx, ctx.session->home(),
                        {QStringLiteral("homing (G28)"), limitMs + kMotionMarginMs,
                         QStringLiteral("the firmware's homing limit, %1 s, and %2 s")
                             .arg(limitMs / 1000)
                             .arg(kMotionMarginMs / 1000)});
}

int runJog(const QStringList& argv) {
    const Args args("jog", argv, kDeviceValueOptions, kDeviceFlags);
    if (!args.parsed())
        return kUsage;
    const double feed = args.numberOption("--feed").value_or(10);
    Context ctx;
    if (args.flag("--runner")) {
        if (!args.expectPositionals(2, "COLUMN (0..2) and a distance D (mm)"))
            return kUsage;
        const auto c = args.number(0, "COLUMN"), d = args.number(1, "D");
        if (!c || !d)
            return kUsage;
        if (int code = open(ctx, args); code != kOk)
            return code;
        return finishMotion(
            ctx, ctx.session->jogRunner(int(*c), *d, feed),
            plannedMotion(QStringLiteral("the jog of runner %1 by %2 mm").arg(int(*c)).arg(*d), std::abs(*d) / feed));
    }
    if (!args.expectPositionals(3, "DX DY DZ (mm)"))
        return kUsage;
    const auto x = args.number(0, "DX"), y = args.number(1, "DY"), z = args.number(2, "DZ");
    if (!x || !y || !z)
        return kUsage;
    if (int code = open(ctx, args); code != kOk)
        return code;
    return finishMotion(ctx, ctx.session->jogBy(*x, *y, *z, feed),
                        plannedMotion(QStringLiteral("the jog by (%1, %2, %3) mm").arg(*x).arg(*y).arg(*z),
                                      std::hypot(*x, *y, *z) / feed));
}

int runMove(const QStringList& argv) {
    const Args args("move", argv, kDeviceValueOptions, kDeviceFlags);
    if (!args.parsed())
        return kUsage;
    if (!args.expectPositionals(3, "X Y Z (mm)"))
        return kUsage;
    const auto x = args.number(0, "X"), y = args.number(1, "Y"), z = args.number(2, "Z");
    if (!x || !y || !z)
        return kUsage;
    Context ctx;
    if (int c = open(ctx, args); c != kOk)
        return c;
    const double feed = args.numberOption("--feed").value_or(20);
    // From where the robot reported it is (known once homed; a robot not homed is refused the move).
    const RobotPosition& at = ctx.session->position();
    const double lengthMm = ctx.session->positionKnown() ? std::hypot(*x - at.xMm, *y - at.yMm, *z - at.zMm) : 0;
    return finishMotion(
        ctx, ctx.session->moveTo(*x, *y, *z, feed),
        plannedMotion(QStringLiteral("the move to (%1, %2, %3) mm").arg(*x).arg(*y).arg(*z), lengthMm / feed));
}

int runClearAlarm(const QStringList& argv) {
    const Args args("clear-alarm", argv, kDeviceValueOptions, kDeviceFlags);
    if (!args.parsed())
        return kUsage;
    Context ctx;
    if (int c = open(ctx, args); c != kOk)
        return c;
    const AlarmInfo was = ctx.session->alarm();
    if (int c = refusedOr(ctx, ctx.session->clearAlarm(), kOk); c != kOk)
        return c;
    Waiter w(5000);
    QObject::connect(ctx.session.get(), &RobotSession::alarmCleared, w.scope(), [&] { w.done(kOk); });
    QObject::connect(ctx.session.get(), &RobotSession::commandFailed, w.scope(),
                     [&](const QString& c, const QString& why) { w.done(kRefused, c + QStringLiteral(": ") + why); });
    if (int c = w.wait(); c != kOk)
        return ctx.fail(c, w.message().isEmpty() ? QStringLiteral("no answer to M999") : w.message());
    if (ctx.json)
        printJson({{"ok", true}, {"cleared", was.code}});
    else
        out(QStringLiteral("alarm %1 cleared: motors off, home before moving").arg(was.code));
    return kOk;
}

int runGrip(const QStringList& argv) {
    const Args args("grip", argv, kDeviceValueOptions, kDeviceFlags);
    if (!args.parsed())
        return kUsage;
    if (!args.expectPositionals(1, "ANGLE (degrees, 0..180)"))
        return kUsage;
    const auto a = args.number(0, "ANGLE");
    if (!a)
        return kUsage;
    Context ctx;
    ctx.json = args.flag("--json");
    ctx.command = args.command();
    if (const Result r = RobotSession::checkGripperAngle(*a); !r)
        return ctx.fail(kUsage, r.message() + QStringLiteral(" (argument ANGLE); nothing sent"));
    if (int c = open(ctx, args); c != kOk)
        return c;
    if (int c = refusedOr(ctx, ctx.session->gripper(*a), kOk); c != kOk)
        return c;
    Waiter w(5000);
    QString failure;
    QObject::connect(ctx.session.get(), &RobotSession::commandFailed, w.scope(),
                     [&](const QString&, const QString& why) { failure = why; });
    QObject::connect(ctx.session->protocol(), &LineProtocol::drained, w.scope(), [&] { w.done(kOk); });
    w.wait();
    if (!failure.isEmpty())
        return ctx.fail(kRefused, failure);
    if (ctx.json)
        printJson({{"ok", true}, {"angleDeg", *a}});
    else
        out(QStringLiteral("gripper commanded to %1° (the firmware took M280; it reports no servo angle)")
                .arg(num(*a, 1)));
    return kOk;
}

int runSettings(const QStringList& argv) {
    const Args args("settings", argv, kDeviceValueOptions, kDeviceFlags);
    if (!args.parsed())
        return kUsage;
    const QString sub = args.positionals().value(0, QStringLiteral("show"));
    if (sub != "show" && sub != "store" && sub != "load" && sub != "reset") {
        err("deltactl settings: expected show|store|load|reset");
        return kUsage;
    }
    Context ctx;
    if (int c = open(ctx, args); c != kOk)
        return c;
    RobotSession* s = ctx.session.get();
    Waiter w(10000);
    QStringList lines;
    QObject::connect(s, &RobotSession::commandFailed, w.scope(),
                     [&](const QString& c, const QString& why) { w.done(kRefused, c + ": " + why); });
    QObject::connect(s, &RobotSession::settingsReported, w.scope(), [&](const QStringList& l) {
        lines = l;
        w.done(kOk);
    });
    Result r = sub == "store"   ? s->storeSettings()
               : sub == "load"  ? s->loadSettings()
               : sub == "reset" ? s->factoryResetSettings()
                                : Result();
    if (!r)
        return refusedOr(ctx, r, kRefused);
    if (const Result q = s->requestSettings(); !q)
        return refusedOr(ctx, q, kRefused);
    if (int c = w.wait(); c != kOk)
        return ctx.fail(c, w.message());
    if (ctx.json)
        printJson({{"ok", true}, {"settings", QJsonArray::fromStringList(lines)}});
    else
        for (const QString& l : lines)
            out(l.startsWith(QLatin1String("echo:")) ? l.mid(5) : l);
    return kOk;
}

} // namespace

void registerDeviceCommands(Registry& r) {
    const QString g = QStringLiteral("Device");
    r.add({"ports", g, "ports [--json]", "list serial ports, running deltasim ptys and the simulated robot",
           "Lists every port deltactl can use with --port: the simulated robot ('sim'), USB serial ports, and\n"
           "deltasim ptys linked as /tmp/deltasim-* or $XDG_RUNTIME_DIR/deltasim-*.",
           runPorts});
    r.add(
        {"status", g, "status [--port P] [--json]", "firmware, state, position and switches", kDeviceHelp, runStatus});
    r.add({"home", g, "home [--port P] [--json]", "home all columns (G28)", kDeviceHelp, runHome});
    r.add({"clear-alarm", g, "clear-alarm [--port P] [--json]", "clear a standing alarm (M999); home afterwards",
           kDeviceHelp, runClearAlarm});
    r.add({"jog", g, "jog DX DY DZ [--feed MM_PER_S] | jog --runner COLUMN D [--feed MM_PER_S]",
           "relative move of the effector, or of one runner (M1104)", kDeviceHelp, runJog});
    r.add({"move", g, "move X Y Z [--feed MM_PER_S]", "straight move to a point, checked against the workspace first",
           kDeviceHelp, runMove});
    r.add({"grip", g, "grip ANGLE", "gripper servo angle (0..180°)", kDeviceHelp, runGrip});
    r.add({"run", g, "run FILE [--resume | --restart] [--no-home] [--resume-on-pause]",
           "validate a G-code file against the workspace, then stream it with progress",
           "Every offending line is reported before anything is sent (exit 3). A progress bar on a terminal,\n"
           "plain progress lines otherwise. A link drop of up to 10 s is bridged (the lines the firmware\n"
           "did not confirm are resent; its numbering runs none twice). A run cut off for longer, or a\n"
           "deltactl that was killed, continues with --resume: the firmware's own count of the job's\n"
           "commands that ran (M1108) says where; nothing runs twice, nothing is skipped. While such a\n"
           "run is recorded (~/.local/state/deltastudio/jobs), a plain 'run' of the file is refused;\n"
           "--restart runs it from the start.\n"
           "A robot that is not homed (or has not reported its position) is homed first (G28; said on stderr),\n"
           "and the check starts from the position it then reports; --no-home refuses instead (exit 5,\n"
           "nothing sent).\n"
           "The program's M117 messages go to stderr; at its M0/M1 the robot holds once every move before it\n"
           "is done, the line's comment is shown and Enter resumes (--resume-on-pause: at once). M2/M30 end\n"
           "the job: nothing after them is sent.\n" +
               kDeviceHelp,
           runRun});
    r.add({"pid", g,
           "pid get C | pid set C P I D [F] | pid step C COUNTS MS --out FILE.csv [--decimation R] | pid autotune C "
           "[--relay S --hyst H --cycles N --apply]",
           "column gains (M301), step-response capture to CSV (M1101), relay autotune (M303)", kDeviceHelp, runPid});
    r.add({"settings", g, "settings [show|store|load|reset]", "firmware settings (M503; M500/M501/M502)", kDeviceHelp,
           runSettings});
}

} // namespace delta::cli
