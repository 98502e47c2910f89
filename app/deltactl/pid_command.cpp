// deltactl pid: a column's gains (M301), a step-response capture to CSV (M1101) and the relay autotune (M303),
// each wait bounded by what it waits for and a motion past its bound stopped.
#include "app/deltactl/device_context.h"

#include "core/base/atomic_file.h"
#include "core/portable/protocol.h"

#include <algorithm>
#include <optional>
#include <string>

namespace delta::cli {

namespace {

using namespace delta::device;

// A command's refusal (its exit code, printed), or the wait for its answer.
int sentThenWait(Context& ctx, Waiter& w, const Result& sent) {
    if (!sent)
        return refusedOr(ctx, sent, kRefused);
    return waitOrStop(ctx, w);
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
    if (int c = sentThenWait(ctx, w, p.sub == "get" ? s->requestGains(p.column) : s->setGains(p.gains)); c != kOk)
        return c;
    return ctx.report({{"column", p.column},
                       {"kp", gains.kp},
                       {"ki", gains.ki},
                       {"kd", gains.kd},
                       {"frictionPwm", gains.frictionPwm}},
                      QStringLiteral("column %1: P %2 I %3 D %4 F %5")
                          .arg(p.column)
                          .arg(num(gains.kp, 4), num(gains.ki, 4), num(gains.kd, 4), num(gains.frictionPwm, 2)));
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
    if (int c = sentThenWait(ctx, w, s->captureStep(p.column, p.stepCounts, p.stepMs, p.decimation)); c != kOk)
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
    return ctx.report({{"samples", int(cap.samples.size())}, {"file", outPath}},
                      QStringLiteral("%1 samples (CRC ok) written to %2").arg(cap.samples.size()).arg(outPath));
}

int pidAutotune(Context& ctx, const PidCommand& p, const Args& args, Waiter& w) {
    AutotuneResult result;
    QObject::connect(ctx.session.get(), &RobotSession::autotuneFinished, w.scope(), [&](const AutotuneResult& a) {
        result = a;
        w.done(kOk);
    });
    const Result sent = ctx.session->autotune(p.column, int(args.numberOption("--relay").value_or(80)),
                                              int(args.numberOption("--hyst").value_or(5)),
                                              int(args.numberOption("--cycles").value_or(5)), args.flag("--apply"));
    if (int c = sentThenWait(ctx, w, sent); c != kOk)
        return c;
    return ctx.report({{"column", p.column},
                       {"ku", result.ku},
                       {"tuS", result.tuS},
                       {"kp", result.kp},
                       {"ki", result.ki},
                       {"kd", result.kd},
                       {"applied", result.applied}},
                      QStringLiteral("column %1: Ku %2 Tu %3 s -> P %4 I %5 D %6%7")
                          .arg(p.column)
                          .arg(num(result.ku, 4), num(result.tuS, 4), num(result.kp, 4), num(result.ki, 4),
                               num(result.kd, 4), result.applied ? " (applied)" : ""));
}

} // namespace

int runPid(const QStringList& argv) {
    const Args args("pid", argv, kDeviceValueOptions, kDeviceFlags);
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

} // namespace delta::cli
