// deltactl's device commands: ports, status, home, jog, move, grip, run, pid, settings — over a RobotSession on --port
// sim|PATH.
#include "app/deltactl/cli.h"
#include "app/deltactl/signal_pipe.h"

#include "core/portable/protocol.h"

#include "core/base/atomic_file.h"
#include "core/base/number_format.h"
#include "device/job_resume.h"
#include "device/job_streamer.h"
#include "device/port_discovery.h"
#include "device/robot_session.h"

#include <QCoreApplication>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QFile>
#include <QFileInfo>
#include <QJsonArray>
#include <QTimer>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <limits>
#include <memory>
#include <unistd.h>

namespace delta::cli {

namespace {

using namespace delta::device;

// Device exit codes (beyond the shared 0..3; documented in docs/device.md and --help).
constexpr int kNoConnection = 4; // the port could not be opened or the firmware did not answer
constexpr int kRefused = 5;      // the robot refused: wrong state, alarm, not homed, firmware error
constexpr int kLinkLost = 6;     // the link dropped during the command

const QStringList kValueOptions = {"--profile",    "--port",  "--baud", "--feed",   "--out",
                                   "--decimation", "--relay", "--hyst", "--cycles", "--timeout"};
const QStringList kFlags = {"--json", "--apply", "--runner", "--resume", "--restart"};

// Runs the event loop until `done` is called or the timeout passes (then kFailed with
// `lateMessage`); returns the exit code given.
class Waiter {
public:
    explicit Waiter(int timeoutMs, QString lateMessage = QStringLiteral("timed out")) {
        timer_.setSingleShot(true);
        QObject::connect(&timer_, &QTimer::timeout, &loop_, [this, late = std::move(lateMessage)] {
            code_ = kFailed;
            message_ = late;
            timedOut_ = finished_ = true; // what comes after the bound changes neither
            loop_.quit();
        });
        timer_.start(timeoutMs);
    }
    void done(int code, QString message = {}) {
        if (finished_)
            return;
        finished_ = true;
        code_ = code;
        message_ = std::move(message);
        loop_.quit();
    }
    int wait() {
        if (!finished_)
            loop_.exec();
        return code_;
    }
    const QString& message() const { return message_; }
    bool timedOut() const { return timedOut_; }
    // The context of every connection whose lambda refers to this waiter: they go with it.
    QObject* scope() { return &loop_; }

private:
    QEventLoop loop_;
    QTimer timer_;
    int code_ = kOk;
    QString message_;
    bool finished_ = false;
    bool timedOut_ = false;
};

struct Context {
    std::unique_ptr<RobotSession> session;
    bool json = false;
    QString command;
    Context() = default;
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;
    // Every command leaves the firmware as a plain sender expects it (plain framing, no
    // auto-report, no halt on refusal); a restore that is not confirmed is said on stderr.
    ~Context() {
        if (!session)
            return;
        if (const Result r = session->disconnectFromRobot(); !r)
            err(QStringLiteral("deltactl %1: %2").arg(command, r.message()));
    }
    int fail(int code, const QString& why) const {
        if (json)
            printJson({{"ok", false}, {"error", why}, {"exit", code}});
        else
            err(QStringLiteral("deltactl %1: %2").arg(command, why));
        return code;
    }
};

// Parses the shared options, loads the profile and connects. Returns an exit code != kOk on failure.
int open(Context& ctx, const Args& args) {
    ctx.json = args.flag("--json");
    ctx.command = args.command();
    const auto lp = loadProfile(args);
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
    return kOk;
}

// The longest a motion command may take: twice its planned time (its length over its feed; the
// plan leaves out acceleration and the settle) plus kMotionMarginMs for the lines' round trips.
constexpr int kMotionMarginMs = 10000;
struct MotionBound {
    QString what;    // "the move to (x, y, z) mm"
    int ms = 0;      // the bound
    QString planned; // how it was derived
};
MotionBound plannedMotion(const QString& what, double plannedS) {
    return {what, kMotionMarginMs + int(2000.0 * plannedS),
            QStringLiteral("planned %1 s: twice that and %2 s").arg(num(plannedS, 1)).arg(kMotionMarginMs / 1000)};
}

QString positionText(const RobotSession& s);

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
    return QStringLiteral("sent the stop (%1), but the robot did not report idle within %2 s: it may still be moving; "
                          "deltactl status shows where it is")
        .arg(how)
        .arg(kStopConfirmMs / 1000);
}

// Waits for the session to come back to Idle after a motion command (or to fail), at most bound.ms;
// past it, stops the robot (stopOverrun) and says so.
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
    const int code = w.wait();
    if (w.timedOut())
        return ctx.fail(code, w.message() + QStringLiteral("; ") + stopOverrun(ctx));
    if (code != kOk)
        return ctx.fail(code, w.message());
    return kOk;
}

// A job's wait has no fixed limit (a hold lasts as long as the user wants), but while it streams
// over a working link the robot must finish a command within what the commands in flight and
// the moves planned may take (LineProtocol::pendingBoundMs()): no command finished for longer
// while the firmware still answers (busy, say) stops the robot and ends the run with kFailed.
// Connect it before the run's own JobStreamer::aborted handler: the stop it asks for ends the
// wait with its message.
void watchJobProgress(Waiter& w, JobStreamer& streamer, Context& ctx, QTimer& tick, QElapsedTimer& since) {
    since.start();
    auto stalled = std::make_shared<QString>();
    QObject::connect(&streamer, &JobStreamer::progressed, w.scope(), [&since] { since.start(); });
    // A reconnect has its own bound; the time starts again once the link is back.
    QObject::connect(ctx.session.get(), &RobotSession::linkInterrupted, w.scope(), [&since] { since.start(); });
    QObject::connect(ctx.session.get(), &RobotSession::linkResumed, w.scope(), [&since] { since.start(); });
    QObject::connect(&streamer, &JobStreamer::aborted, w.scope(), [&w, stalled] {
        if (!stalled->isEmpty())
            w.done(kFailed, *stalled);
    });
    QObject::connect(&tick, &QTimer::timeout, w.scope(), [&w, &streamer, &ctx, &since, &tick, stalled] {
        const JobStreamer::State st = streamer.state();
        const LineProtocol* p = ctx.session->protocol();
        if ((st != JobStreamer::State::Streaming && st != JobStreamer::State::Finishing) || !p ||
            p->state() != LineProtocol::State::Ready) {
            since.start(); // held, or reconnecting (that has its own bound)
            return;
        }
        // A firmware silent since the last progress is the link's to judge (linkDead, its own
        // bound): this is for one that still answers (busy) and finishes nothing.
        const qint64 bound = p->pendingBoundMs();
        if (since.elapsed() <= bound || p->silentMs() + 1000 >= since.elapsed())
            return;
        tick.stop();
        *stalled = QStringLiteral("no command of the job finished for %1 s, longer than the %2 s that its %3 commands "
                                  "in flight and the moves planned may take (planned %4 s): the robot did not finish "
                                  "what follows source line %5; stopped it (quick stop)")
                       .arg(num(since.elapsed() / 1000.0, 1), num(bound / 1000.0, 1))
                       .arg(p->inFlightCount())
                       .arg(num(p->pendingRunS(), 1))
                       .arg(streamer.progress().linesDone);
        if (!streamer.abort()) // ends the wait through aborted() once the robot reported the stop
            w.done(kFailed, *stalled);
    });
    tick.start(1000);
}

// What the robot reported, and null (JSON) or "unknown" (text) for what it did not.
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
    if (ctx.json)
        printJson(
            {{"ok", true}, {"state", robotStateName(ctx.session->state())}, {"position", positionJson(*ctx.session)}});
    else
        out(positionText(*ctx.session));
    return kOk;
}

// The exit code of a command the session refused before sending anything.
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

// The end of every motion command: a refusal becomes its exit code; otherwise waits for the
// robot to come back to Idle (within the bound) and prints where it is.
int finishMotion(Context& ctx, const Result& sent, const MotionBound& bound) {
    if (int c = refusedOr(ctx, sent, kOk); c != kOk)
        return c;
    if (int c = waitIdle(ctx, bound); c != kOk)
        return c;
    return printPosition(ctx);
}

// ---- commands ----

int runPorts(const QStringList& argv) {
    const Args args("ports", argv, kValueOptions, kFlags);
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
    const Args args("status", argv, kValueOptions, kFlags);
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
             {"protocolVersion", f.protocolVersion},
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
    out(QStringLiteral("firmware: %1 (protocol %2, %3 framing)")
            .arg(f.firmwareName.isEmpty() ? QStringLiteral("unknown") : f.firmwareName)
            .arg(f.protocolVersion)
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
    const Args args("home", argv, kValueOptions, kFlags);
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
    const Args args("jog", argv, kValueOptions, kFlags);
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
    const Args args("move", argv, kValueOptions, kFlags);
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
    const Args args("clear-alarm", argv, kValueOptions, kFlags);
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
    const Args args("grip", argv, kValueOptions, kFlags);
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
        out(QStringLiteral("gripper at %1°").arg(num(*a, 1)));
    return kOk;
}

int runRun(const QStringList& argv) {
    const Args args("run", argv, kValueOptions, kFlags);
    if (!args.parsed())
        return kUsage;
    if (!args.expectPositionals(1, "a G-code FILE"))
        return kUsage;
    const bool resume = args.flag("--resume"), restart = args.flag("--restart");
    const QString file = args.positionals().first();
    if (resume && restart) {
        err(QStringLiteral("deltactl run: --resume and --restart exclude each other"));
        return kUsage;
    }
    // What ran of this job before: the record names the firmware's job line count (M1108) of
    // the run in progress; the firmware's count says how far it got (docs/device.md).
    QByteArray sha;
    Context ctx;
    ctx.json = args.flag("--json");
    ctx.command = args.command();
    if (const Result h = JobResumeStore::hashFile(file, sha); !h)
        return ctx.fail(kFailed, h.message());
    const JobResumeStore store;
    QString recordError;
    const std::optional<JobResumeRecord> record = store.load(sha, &recordError);
    if (!recordError.isEmpty())
        return ctx.fail(kFailed, recordError);
    if (resume && !record)
        return ctx.fail(kFailed,
                        QStringLiteral("no interrupted run of %1 is recorded (in %2): it finished, or never ran "
                                       "here; nothing sent")
                            .arg(file, store.pathFor(sha).section(QLatin1Char('/'), 0, -2)));
    if (!resume && !restart && record)
        return ctx.fail(kRefused,
                        QStringLiteral("an interrupted run of %1 is recorded (%2): continue it with --resume, or "
                                       "run it from the start with --restart; nothing sent")
                            .arg(file, store.pathFor(sha)));
    if (int c = open(ctx, args); c != kOk)
        return c;
    JobResumeRecord next;
    next.file = QFileInfo(file).absoluteFilePath();
    next.sha256 = sha;
    next.tag = JobResumeStore::newTag();
    next.firmware = ctx.session->firmware().firmwareName;
    if (resume) {
        if (!ctx.session->firmware().jobLineCount)
            return ctx.fail(kRefused,
                            QStringLiteral("cannot resume: the firmware has no job line count (Cap:JOB_LINE_COUNT)"));
        Waiter q(5000);
        JobLineCount count;
        QString why;
        if (const Result r = ctx.session->requestJobLineCount([&](const JobLineCount& j, const QString& e) {
                count = j;
                why = e;
                q.done(e.isEmpty() ? int(kOk) : kRefused, e);
            });
            !r)
            return ctx.fail(kRefused, r.message());
        if (const int c = q.wait(); c != kOk)
            return ctx.fail(c, QStringLiteral("cannot read the firmware's job line count: %1").arg(q.message()));
        quint64 before = 0;
        if (count.tag == record->tag) {
            before = record->commandsBefore;
        } else if (record->previousTag != 0 && count.tag == record->previousTag) {
            before = record->previousCommandsBefore;
        } else {
            return ctx.fail(kRefused,
                            QStringLiteral("cannot resume exactly: the firmware's job line count is not this run's "
                                           "(tag %1, %2 lines; the record has tag %3): the board restarted or ran "
                                           "another job since, so what ran is unknown; nothing sent. Home it and "
                                           "run the job with --restart")
                                .arg(count.tag)
                                .arg(count.lines)
                                .arg(record->tag));
        }
        next.commandsBefore = before + count.lines;
        next.previousTag = quint16(count.tag);
        next.previousCommandsBefore = before;
        if (!ctx.json)
            out(QStringLiteral("resuming %1: the firmware ran %2 of its commands; sending from command %3")
                    .arg(file)
                    .arg(next.commandsBefore)
                    .arg(next.commandsBefore + 1));
    }
    if (const Result s = store.save(next); !s)
        return ctx.fail(kFailed, s.message());
    JobStreamer streamer(ctx.session.get());
    streamer.setJobTag(next.tag);
    streamer.setSkipCommands(next.commandsBefore);
    const bool tty = !ctx.json && ::isatty(STDOUT_FILENO);
    Waiter w(std::numeric_limits<int>::max()); // ~25 days: the bound is watchJobProgress's
    QTimer progressTick;
    QElapsedTimer sinceProgress;
    watchJobProgress(w, streamer, ctx, progressTick, sinceProgress);
    double lastPrint = -1;
    QObject::connect(&streamer, &JobStreamer::progressed, w.scope(), [&](const JobProgress& p) {
        const double pct = 100.0 * p.fraction();
        if (tty) {
            if (pct - lastPrint < 0.1 && p.commandsDone != p.commandsTotal)
                return;
            lastPrint = pct;
            const int width = 30, filled = int(pct / 100.0 * width);
            std::fprintf(stdout, "\r[%s%s] %5.1f %%  line %llu/%llu  ETA %s ", QByteArray(filled, '#').constData(),
                         QByteArray(width - filled, '.').constData(), pct,
                         (unsigned long long)(p.executingLine ? p.executingLine : p.linesDone),
                         (unsigned long long)p.linesTotal, p.etaKnown ? formatDuration(p.etaS).c_str() : "unknown");
            std::fflush(stdout);
        } else if (!ctx.json && pct - lastPrint >= 5.0) {
            lastPrint = pct;
            out(QStringLiteral("%1 % line %2/%3 eta %4")
                    .arg(num(pct, 1))
                    .arg(p.executingLine ? p.executingLine : p.linesDone)
                    .arg(p.linesTotal)
                    .arg(p.etaKnown ? QString::fromStdString(formatDuration(p.etaS)) : QStringLiteral("unknown")));
        }
    });
    QObject::connect(&streamer, &JobStreamer::finished, w.scope(), [&](const JobProgress&) { w.done(kOk); });
    QObject::connect(&streamer, &JobStreamer::failed, w.scope(), [&](const QString& why) {
        w.done(why.contains(QLatin1String("link lost")) ? kLinkLost : kRefused, why);
    });
    QObject::connect(&streamer, &JobStreamer::linkWaiting, w.scope(), [&](const QString& why) {
        if (!ctx.json)
            err(QStringLiteral("deltactl run: %1").arg(why));
    });
    ctx.session->setAutoReconnect(10000);
    // Job control: Ctrl-Z (SIGTSTP) holds the robot (the firmware's feed hold) and stops deltactl
    // once it is held; `fg` (SIGCONT) resumes the job. Ctrl-C (SIGINT) or SIGTERM aborts the job
    // (the firmware's quick stop) and exits with 128 + the signal, through the restore of the
    // firmware's defaults as every command (plain framing, no position reports).
    SignalPipe signalPipe({SIGTSTP, SIGCONT, SIGINT, SIGTERM});
    bool stopWanted = false;
    int interrupted = 0;
    QTimer holdTimeout;
    holdTimeout.setSingleShot(true);
    const auto note = [&](const QString& text) {
        if (ctx.json)
            return;
        if (tty)
            std::fputc('\n', stdout);
        err(QStringLiteral("deltactl run: %1").arg(text));
    };
    // Resumes on SIGCONT only (`fg`, `bg`, kill -CONT), never because stopSelf() returned: in a
    // process group without a job-control shell (an orphaned group, e.g. one started by setsid or
    // left behind by its shell) the kernel discards SIGTSTP's stop, so stopSelf() returns at once
    // and the robot must stay held until SIGCONT comes.
    bool held = false; // stopped (or meant to be) with the robot held: SIGCONT resumes
    QTimer notStopped;
    notStopped.setSingleShot(true);
    const auto stopNow = [&] {
        if (!stopWanted)
            return;
        stopWanted = false;
        holdTimeout.stop();
        held = true;
        signalPipe.stopSelf(); // stopped here until `fg`; SIGCONT's handler then writes to the pipe
        notStopped.start(200);
    };
    QObject::connect(&notStopped, &QTimer::timeout, w.scope(), [&] {
        if (held)
            note(QStringLiteral("not stopped: this process group has no job control (orphaned), so the system ignores "
                                "SIGTSTP; the robot stays held: SIGCONT resumes, SIGINT aborts"));
    });
    QObject::connect(&streamer, &JobStreamer::paused, w.scope(), [&] {
        const JobProgress& p = streamer.progress();
        note(p.executingLine != 0 ? QStringLiteral("held in source line %1 (fg resumes)").arg(p.executingLine)
                                  : QStringLiteral("held after source line %1 (fg resumes)").arg(p.linesDone));
        stopNow();
    });
    QObject::connect(&holdTimeout, &QTimer::timeout, w.scope(), [&] {
        note(QStringLiteral("the robot did not report held within 10 s; stopping anyway"));
        stopNow();
    });
    QObject::connect(&streamer, &JobStreamer::aborted, w.scope(), [&](const QString& why) {
        if (!interrupted) {
            w.done(kRefused, why);
            return;
        }
        // The exit (Context) restores the firmware's defaults: plain framing, no position reports.
        w.done(128 + interrupted, QStringLiteral("interrupted: %1").arg(why));
    });
    QObject::connect(&signalPipe, &SignalPipe::raised, w.scope(), [&](int signo) {
        const JobStreamer::State st = streamer.state();
        if (signo == SIGTSTP) {
            stopWanted = true;
            if (st == JobStreamer::State::Streaming || st == JobStreamer::State::Finishing) {
                if (const Result rr = streamer.pause(); !rr) {
                    note(QStringLiteral("%1; stopping without holding the robot").arg(rr.message()));
                    stopNow();
                    return;
                }
                note(QStringLiteral("holding the robot..."));
                holdTimeout.start(10000);
            } else if (st != JobStreamer::State::Pausing) {
                stopNow(); // held already, or nothing runs
            }
        } else if (signo == SIGCONT) {
            if (stopWanted || (!held && st != JobStreamer::State::Paused))
                return; // a hold still on its way stops deltactl once held; nothing to resume
            held = false;
            notStopped.stop();
            if (st == JobStreamer::State::Pausing || st == JobStreamer::State::Paused) {
                note(QStringLiteral("resuming"));
                if (const Result rr = streamer.resume(); !rr)
                    note(rr.message());
            }
        } else if (!interrupted) {
            interrupted = signo;
            note(QStringLiteral("interrupted: aborting the job and stopping the robot"));
            if (!streamer.abort())
                w.done(128 + signo, QStringLiteral("interrupted"));
        }
    });
    QObject::connect(&streamer, &JobStreamer::started, w.scope(), [&](const JobCheck& c) {
        if (!ctx.json)
            out(QStringLiteral("checked: %1 commands, %2 mm of path, robot time %3")
                    .arg(c.commands)
                    .arg(num(c.pathMm, 1))
                    .arg(jobTimeText(c)));
    });
    // The estimate needs what the firmware plans with (read when connecting).
    if (ctx.session->machineMotionPending()) {
        Waiter m(5000);
        QObject::connect(ctx.session.get(), &RobotSession::machineMotionChanged, m.scope(), [&] { m.done(kOk); });
        if (ctx.session->machineMotionPending())
            m.wait();
    }
    const Result r = streamer.runFile(file);
    if (!r) {
        if (record)
            store.save(*record); // nothing of this run was sent: the record before stands
        else
            store.remove(sha);
        const JobCheck& c = streamer.lastCheck();
        const int code = !c.fatal.isEmpty() ? int(kFailed) : int(kUnreachable);
        if (ctx.json) {
            QJsonArray problems;
            for (const JobProblem& p : c.problems)
                problems.append(QJsonObject{{"line", double(p.line)}, {"text", p.text}, {"reason", p.reason}});
            printJson({{"ok", false}, {"error", r.message()}, {"problems", problems}, {"exit", code}});
            return code;
        }
        return ctx.fail(code, r.message());
    }
    const int code = w.wait();
    if (tty)
        std::fputc('\n', stdout);
    if (code != kOk)
        return ctx.fail(code, w.message() + QStringLiteral("; the record of this run is kept: continue with "
                                                           "'deltactl run --resume %1'")
                                                .arg(file));
    store.remove(sha);
    const JobProgress& p = streamer.progress();
    if (ctx.json)
        printJson({{"ok", true},
                   {"lines", double(p.linesTotal)},
                   {"commands", double(p.commandsDone)},
                   {"pathMm", p.pathTotalMm},
                   {"elapsedS", p.elapsedS},
                   {"estimatedS", streamer.lastCheck().estimateKnown ? QJsonValue(streamer.lastCheck().estimatedS)
                                                                     : QJsonValue(QJsonValue::Null)},
                   {"homingsNotEstimated", double(streamer.lastCheck().homings)}});
    else
        out(QStringLiteral("done: %1 commands, %2 mm of path in %3 s")
                .arg(p.commandsDone)
                .arg(num(p.pathTotalMm, 1))
                .arg(num(p.elapsedS, 1)));
    return kOk;
}

// Waits for `w`; past its bound a motion still under way (a capture, an autotune, a jog) is
// stopped (stopOverrun) and the message says so.
int waitOrStop(Context& ctx, Waiter& w) {
    const int code = w.wait();
    if (code == kOk)
        return kOk;
    const RobotState st = ctx.session->state();
    if (w.timedOut() && (st == RobotState::Jogging || st == RobotState::Homing))
        return ctx.fail(code, w.message() + QStringLiteral("; ") + stopOverrun(ctx));
    return ctx.fail(code, w.message());
}

// pid's arguments, checked before connecting.
struct PidCommand {
    QString sub; // get, set, step, autotune
    int column = 0;
    ColumnGains gains;  // set
    int stepCounts = 0; // step
    int stepMs = 0;
    int decimation = 1;
};

std::optional<PidCommand> parsePid(const Args& args) {
    const QStringList& pos = args.positionals();
    PidCommand p;
    p.sub = pos.value(0);
    if (p.sub != "get" && p.sub != "set" && p.sub != "step" && p.sub != "autotune") {
        err("deltactl pid: expected get|set|step|autotune");
        return std::nullopt;
    }
    const auto column = args.number(1, "COLUMN");
    if (!column)
        return std::nullopt;
    p.column = int(*column);
    if (p.sub == "set") {
        if (pos.size() < 5) {
            err("deltactl pid set: expected COLUMN P I D [F]");
            return std::nullopt;
        }
        const auto kp = args.number(2, "P"), ki = args.number(3, "I"), kd = args.number(4, "D");
        const auto f = pos.size() > 5 ? args.number(5, "F") : std::optional<double>(0);
        if (!kp || !ki || !kd || !f)
            return std::nullopt;
        p.gains = {p.column, *kp, *ki, *kd, *f, 0};
    } else if (p.sub == "step") {
        if (pos.size() < 4 || !args.value("--out")) {
            err("deltactl pid step: expected COLUMN COUNTS MS --out FILE.csv");
            return std::nullopt;
        }
        const auto counts = args.number(2, "COUNTS"), ms = args.number(3, "MS");
        if (!counts || !ms)
            return std::nullopt;
        p.stepCounts = int(*counts);
        p.stepMs = std::max(0, int(*ms));
        p.decimation = std::max(1, int(args.numberOption("--decimation").value_or(1)));
    }
    return p;
}

// The bound of pid's wait and the message when it passes. An autotune ends within the firmware's
// own limit (it fails it itself, "no oscillation"): that and kMotionMarginMs. A step capture: its
// MS, then its samples on the wire (at most one a millisecond, decimated, ~40 bytes each at 115200
// baud), and kMotionMarginMs.
MotionBound pidBound(const PidCommand& p) {
    namespace pr = portable::protocol;
    if (p.sub == "autotune") {
        const int ms = int(pr::kAutotuneLimitMs) + kMotionMarginMs;
        return {
            QStringLiteral("the autotune of column %1 did not end within %2 s (the firmware's limit, %3 s, and %4 s)")
                .arg(p.column)
                .arg(ms / 1000)
                .arg(pr::kAutotuneLimitMs / 1000)
                .arg(kMotionMarginMs / 1000),
            ms,
            {}};
    }
    if (p.sub == "step") {
        const int transferMs = int(double(p.stepMs) / p.decimation * 40.0 / 11.52);
        const int ms = p.stepMs + transferMs + kMotionMarginMs;
        return {QStringLiteral("the step capture of column %1 did not end within %2 s (its %3 ms, %4 s for its samples "
                               "on the wire and %5 s)")
                    .arg(p.column)
                    .arg(num(ms / 1000.0, 1))
                    .arg(p.stepMs)
                    .arg(num(transferMs / 1000.0, 1))
                    .arg(kMotionMarginMs / 1000),
                ms,
                {}};
    }
    return {QStringLiteral("column %1 did not answer within 5 s").arg(p.column), 5000, {}};
}

int pidGains(Context& ctx, const PidCommand& p, Waiter& w) {
    RobotSession* s = ctx.session.get();
    ColumnGains gains;
    QObject::connect(s, &RobotSession::gainsReported, w.scope(), [&](const ColumnGains& g) {
        if (g.column == p.column) {
            gains = g;
            w.done(kOk);
        }
    });
    if (const Result r = p.sub == "get" ? s->requestGains(p.column) : s->setGains(p.gains); !r)
        return refusedOr(ctx, r, kRefused);
    if (int c = waitOrStop(ctx, w); c != kOk)
        return c;
    if (ctx.json)
        printJson({{"ok", true},
                   {"column", p.column},
                   {"kp", gains.kp},
                   {"ki", gains.ki},
                   {"kd", gains.kd},
                   {"frictionPwm", gains.frictionPwm}});
    else
        out(QStringLiteral("column %1: P %2 I %3 D %4 F %5")
                .arg(p.column)
                .arg(num(gains.kp, 4), num(gains.ki, 4), num(gains.kd, 4), num(gains.frictionPwm, 2)));
    return kOk;
}

// The capture as CSV, saved atomically (a reader never sees half a file).
int pidStep(Context& ctx, const PidCommand& p, const QString& outPath, Waiter& w) {
    RobotSession* s = ctx.session.get();
    StepCapture cap;
    QObject::connect(s, &RobotSession::stepCaptured, w.scope(), [&](const StepCapture& c) {
        cap = c;
        w.done(kOk);
    });
    QObject::connect(s, &RobotSession::captureFailed, w.scope(), [&](const QString& why) { w.done(kFailed, why); });
    if (const Result r = s->captureStep(p.column, p.stepCounts, p.stepMs, p.decimation); !r)
        return refusedOr(ctx, r, kRefused);
    if (int c = waitOrStop(ctx, w); c != kOk)
        return c;
    std::string csv = "index,time_us,setpoint_counts,position_counts,output_pwm\n";
    for (const CaptureSample& x : cap.samples)
        csv += QStringLiteral("%1,%2,%3,%4,%5\n")
                   .arg(x.index)
                   .arg(x.timeUs)
                   .arg(x.setpoint)
                   .arg(x.position)
                   .arg(x.output)
                   .toStdString();
    if (const std::string e = saveFileAtomically(outPath.toStdString(), csv); !e.empty())
        return ctx.fail(kFailed, QString::fromStdString(e));
    if (ctx.json)
        printJson({{"ok", true}, {"samples", int(cap.samples.size())}, {"file", outPath}});
    else
        out(QStringLiteral("%1 samples (CRC ok) written to %2").arg(cap.samples.size()).arg(outPath));
    return kOk;
}

int pidAutotune(Context& ctx, const PidCommand& p, const Args& args, Waiter& w) {
    AutotuneResult result;
    QObject::connect(ctx.session.get(), &RobotSession::autotuneFinished, w.scope(), [&](const AutotuneResult& a) {
        result = a;
        w.done(kOk);
    });
    if (const Result r = ctx.session->autotune(p.column, int(args.numberOption("--relay").value_or(80)),
                                               int(args.numberOption("--hyst").value_or(5)),
                                               int(args.numberOption("--cycles").value_or(5)), args.flag("--apply"));
        !r)
        return refusedOr(ctx, r, kRefused);
    if (int c = waitOrStop(ctx, w); c != kOk)
        return c;
    if (ctx.json)
        printJson({{"ok", true},
                   {"column", p.column},
                   {"ku", result.ku},
                   {"tuS", result.tuS},
                   {"kp", result.kp},
                   {"ki", result.ki},
                   {"kd", result.kd},
                   {"applied", result.applied}});
    else
        out(QStringLiteral("column %1: Ku %2 Tu %3 s -> P %4 I %5 D %6%7")
                .arg(p.column)
                .arg(num(result.ku, 4), num(result.tuS, 4), num(result.kp, 4), num(result.ki, 4), num(result.kd, 4),
                     result.applied ? " (applied)" : ""));
    return kOk;
}

int runPid(const QStringList& argv) {
    const Args args("pid", argv, kValueOptions, kFlags);
    if (!args.parsed())
        return kUsage;
    const std::optional<PidCommand> p = parsePid(args);
    if (!p)
        return kUsage;
    Context ctx;
    if (int c = open(ctx, args); c != kOk)
        return c;
    const MotionBound bound = pidBound(*p);
    Waiter w(bound.ms, bound.what);
    QObject::connect(ctx.session.get(), &RobotSession::commandFailed, w.scope(),
                     [&](const QString& c, const QString& why) { w.done(kRefused, c + ": " + why); });
    if (p->sub == "get" || p->sub == "set")
        return pidGains(ctx, *p, w);
    if (p->sub == "step")
        return pidStep(ctx, *p, *args.value("--out"), w);
    return pidAutotune(ctx, *p, args, w);
}

int runSettings(const QStringList& argv) {
    const Args args("settings", argv, kValueOptions, kFlags);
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

const QString kCommon =
    QStringLiteral("Options: --port sim|PATH (default sim: the in-process simulated robot, fresh each run; a deltasim\n"
                   "pty, e.g. /tmp/deltasim-1, keeps its state between commands), --baud B (115200), --profile FILE,\n"
                   "--json. Exit codes: 0 done, 1 failed, 2 bad arguments, 3 outside the workspace (nothing sent),\n"
                   "4 no connection (port, permission, no answer), 5 refused by the robot (state, alarm, not homed),\n"
                   "6 link lost.");

} // namespace

void registerDeviceCommands(Registry& r) {
    const QString g = QStringLiteral("Device");
    r.add({"ports", g, "ports [--json]", "list serial ports, running deltasim ptys and the simulated robot",
           "Lists every port deltactl can use with --port: the simulated robot ('sim'), USB serial ports, and\n"
           "deltasim ptys linked as /tmp/deltasim-* or $XDG_RUNTIME_DIR/deltasim-*.",
           runPorts});
    r.add({"status", g, "status [--port P] [--json]", "firmware, state, position and switches", kCommon, runStatus});
    r.add({"home", g, "home [--port P] [--json]", "home all columns (G28)", kCommon, runHome});
    r.add({"clear-alarm", g, "clear-alarm [--port P] [--json]", "clear a standing alarm (M999); home afterwards",
           kCommon, runClearAlarm});
    r.add({"jog", g, "jog DX DY DZ [--feed MM_PER_S] | jog --runner COLUMN D [--feed MM_PER_S]",
           "relative move of the effector, or of one runner (M1104)", kCommon, runJog});
    r.add({"move", g, "move X Y Z [--feed MM_PER_S]", "straight move to a point, checked against the workspace first",
           kCommon, runMove});
    r.add({"grip", g, "grip ANGLE", "gripper servo angle (0..180°)", kCommon, runGrip});
    r.add({"run", g, "run FILE [--resume | --restart]",
           "validate a G-code file against the workspace, then stream it with progress",
           "Every offending line is reported before anything is sent (exit 3). A progress bar on a terminal,\n"
           "plain progress lines otherwise. A link drop of up to 10 s is bridged (the lines the firmware\n"
           "did not confirm are resent; its numbering runs none twice). A run cut off for longer, or a\n"
           "deltactl that was killed, continues with --resume: the firmware's own count of the job's\n"
           "commands that ran (M1108) says where; nothing runs twice, nothing is skipped. While such a\n"
           "run is recorded (~/.local/state/deltastudio/jobs), a plain 'run' of the file is refused;\n"
           "--restart runs it from the start.\n" +
               kCommon,
           runRun});
    r.add({"pid", g,
           "pid get C | pid set C P I D [F] | pid step C COUNTS MS --out FILE.csv [--decimation R] | pid autotune C "
           "[--relay S --hyst H --cycles N --apply]",
           "column gains (M301), step-response capture to CSV (M1101), relay autotune (M303)", kCommon, runPid});
    r.add({"settings", g, "settings [show|store|load|reset]", "firmware settings (M503; M500/M501/M502)", kCommon,
           runSettings});
}

} // namespace delta::cli
