// deltactl run: a G-code file checked against the workspace, then streamed with progress, job control
// (Ctrl-Z holds, fg resumes, Ctrl-C aborts) and an exact --resume from the firmware's job line count.
#include "app/deltactl/device_context.h"
#include "app/deltactl/run_trace.h"
#include "app/deltactl/signal_pipe.h"

#include "core/base/number_format.h"
#include "core/portable/protocol.h"
#include "core/program/job_time.h"
#include "device/job_resume.h"
#include "device/job_start.h"
#include "device/job_streamer.h"
#include "device/line_protocol.h"

#include <QElapsedTimer>
#include <QFileInfo>
#include <QJsonArray>
#include <QSocketNotifier>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <unistd.h>

namespace delta::cli {

namespace {

using namespace delta::device;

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

// What ran of this job before: the record names the firmware's job line count (M1108) of the run in
// progress; the firmware's count says how far it got (docs/device.md). Refuses --resume without a
// record, and a plain run with one.
int loadRecord(Context& ctx, const QString& file, bool resume, bool restart, const JobResumeStore& store,
               QByteArray& sha, std::optional<JobResumeRecord>& record) {
    if (const Result h = JobResumeStore::hashFile(file, sha); !h)
        return ctx.fail(kFailed, h.message());
    QString recordError;
    record = store.load(sha, &recordError);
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
    return kOk;
}

// --resume: the commands of the job that ran, from the firmware's job line count and the record.
int resumeFrom(Context& ctx, const QString& file, const JobResumeRecord& record, JobResumeRecord& next) {
    if (!ctx.session->firmware().jobLineCount)
        return ctx.fail(kRefused,
                        QStringLiteral("cannot resume: the firmware has no job line count (Cap:JOB_LINE_COUNT)"));
    Waiter q(5000);
    JobLineCount count;
    if (const Result r = ctx.session->requestJobLineCount([&](const JobLineCount& j, const QString& e) {
            count = j;
            q.done(e.isEmpty() ? int(kOk) : kRefused, e);
        });
        !r)
        return ctx.fail(kRefused, r.message());
    if (const int c = q.wait(); c != kOk)
        return ctx.fail(c, QStringLiteral("cannot read the firmware's job line count: %1").arg(q.message()));
    quint64 before = 0;
    if (count.tag == record.tag) {
        before = record.commandsBefore;
    } else if (record.previousTag != 0 && count.tag == record.previousTag) {
        before = record.previousCommandsBefore;
    } else {
        return ctx.fail(kRefused,
                        QStringLiteral("cannot resume exactly: the firmware's job line count is not this run's "
                                       "(tag %1, %2 lines; the record has tag %3): the board restarted or ran "
                                       "another job since, so what ran is unknown; nothing sent. Home it and "
                                       "run the job with --restart")
                            .arg(count.tag)
                            .arg(count.lines)
                            .arg(record.tag));
    }
    next.commandsBefore = before + count.lines;
    next.previousTag = quint16(count.tag);
    next.previousCommandsBefore = before;
    if (!ctx.json)
        out(QStringLiteral("resuming %1: the firmware ran %2 of its commands; sending from command %3")
                .arg(file)
                .arg(next.commandsBefore)
                .arg(next.commandsBefore + 1));
    return kOk;
}

// Progress: a bar with the time left on a terminal, a line every 5 % otherwise, nothing with --json.
void showProgress(Waiter& w, JobStreamer& streamer, const Context& ctx, bool tty) {
    auto lastPrint = std::make_shared<double>(-1);
    QObject::connect(&streamer, &JobStreamer::progressed, w.scope(), [&ctx, tty, lastPrint](const JobProgress& p) {
        const double pct = 100.0 * p.fraction();
        const quint64 line = p.executingLine ? p.executingLine : p.linesDone;
        const QString eta = p.etaKnown ? QString::fromStdString(formatDuration(p.etaS)) : QStringLiteral("unknown");
        if (tty) {
            if (pct - *lastPrint < 0.1 && p.commandsDone != p.commandsTotal)
                return;
            *lastPrint = pct;
            const int width = 30, filled = int(pct / 100.0 * width);
            std::fprintf(stdout, "\r[%s%s] %5.1f %%  line %llu/%llu  ETA %s ", QByteArray(filled, '#').constData(),
                         QByteArray(width - filled, '.').constData(), pct, (unsigned long long)line,
                         (unsigned long long)p.linesTotal, eta.toLocal8Bit().constData());
            std::fflush(stdout);
        } else if (!ctx.json && pct - *lastPrint >= 5.0) {
            *lastPrint = pct;
            out(QStringLiteral("%1 % line %2/%3 eta %4").arg(num(pct, 1)).arg(line).arg(p.linesTotal).arg(eta));
        }
    });
}

// A line about the run on stderr (none with --json), on its own line below a progress bar on a terminal.
void runNote(const Context& ctx, bool tty, const QString& text) {
    if (ctx.json)
        return;
    if (tty)
        std::fputc('\n', stdout);
    err(QStringLiteral("deltactl run: %1").arg(text));
}

// Job control: Ctrl-Z (SIGTSTP) holds the robot (the firmware's feed hold) and stops deltactl
// once it is held; `fg` (SIGCONT) resumes the job. Ctrl-C (SIGINT) or SIGTERM aborts the job
// (the firmware's quick stop) and exits with 128 + the signal, through the restore of the
// firmware's defaults as every command (plain framing, no position reports).
//
// Resumes on SIGCONT only (`fg`, `bg`, kill -CONT), never because stopSelf() returned: in a
// process group without a job-control shell (an orphaned group, e.g. one started by setsid or
// left behind by its shell) the kernel discards SIGTSTP's stop, so stopSelf() returns at once
// and the robot must stay held until SIGCONT comes.
class JobControl {
public:
    JobControl(Waiter& w, JobStreamer& streamer, const Context& ctx, bool tty)
        : w_(w), streamer_(streamer), ctx_(ctx), tty_(tty), signals_({SIGTSTP, SIGCONT, SIGINT, SIGTERM}) {
        holdTimeout_.setSingleShot(true);
        notStopped_.setSingleShot(true);
        QObject::connect(&notStopped_, &QTimer::timeout, w.scope(), [this] {
            if (held_)
                note(QStringLiteral("not stopped: this process group has no job control (orphaned), so the system "
                                    "ignores SIGTSTP; the robot stays held: SIGCONT resumes, SIGINT aborts"));
        });
        QObject::connect(&streamer, &JobStreamer::paused, w.scope(), [this] {
            if (!stopWanted_)
                return; // a program's pause (ProgramPauses says it)
            const JobProgress& p = streamer_.progress();
            note(p.executingLine != 0 ? QStringLiteral("held in source line %1 (fg resumes)").arg(p.executingLine)
                                      : QStringLiteral("held after source line %1 (fg resumes)").arg(p.linesDone));
            stopNow();
        });
        QObject::connect(&holdTimeout_, &QTimer::timeout, w.scope(), [this] {
            note(QStringLiteral("the robot did not report held within 10 s; stopping anyway"));
            stopNow();
        });
        QObject::connect(&streamer, &JobStreamer::aborted, w.scope(), [this](const QString& why) {
            if (!interrupted_)
                w_.done(kRefused, why);
            else // the exit (Context) restores the firmware's defaults: plain framing, no position reports
                w_.done(128 + interrupted_, QStringLiteral("interrupted: %1").arg(why));
        });
        QObject::connect(&signals_, &SignalPipe::raised, w.scope(), [this](int signo) { onSignal(signo); });
    }
    void note(const QString& text) const { runNote(ctx_, tty_, text); }

private:
    void stopNow() {
        if (!stopWanted_)
            return;
        stopWanted_ = false;
        holdTimeout_.stop();
        held_ = true;
        signals_.stopSelf(); // stopped here until `fg`; SIGCONT's handler then writes to the pipe
        notStopped_.start(200);
    }
    void onSignal(int signo) {
        const JobStreamer::State st = streamer_.state();
        if (signo == SIGTSTP) {
            stopWanted_ = true;
            if (st == JobStreamer::State::Streaming || st == JobStreamer::State::Finishing) {
                if (const Result rr = streamer_.pause(); !rr) {
                    note(QStringLiteral("%1; stopping without holding the robot").arg(rr.message()));
                    stopNow();
                    return;
                }
                note(QStringLiteral("holding the robot..."));
                holdTimeout_.start(10000);
            } else if (st != JobStreamer::State::Pausing) {
                stopNow(); // held already, or nothing runs
            }
        } else if (signo == SIGCONT) {
            if (stopWanted_ || (!held_ && st != JobStreamer::State::Paused))
                return; // a hold still on its way stops deltactl once held; nothing to resume
            held_ = false;
            notStopped_.stop();
            if (st == JobStreamer::State::Pausing || st == JobStreamer::State::Paused) {
                note(QStringLiteral("resuming"));
                if (const Result rr = streamer_.resume(); !rr)
                    note(rr.message());
            }
        } else if (!interrupted_) {
            interrupted_ = signo;
            note(QStringLiteral("interrupted: aborting the job and stopping the robot"));
            if (!streamer_.abort())
                w_.done(128 + signo, QStringLiteral("interrupted"));
        }
    }

    Waiter& w_;
    JobStreamer& streamer_;
    const Context& ctx_;
    const bool tty_;
    SignalPipe signals_;
    QTimer holdTimeout_;
    QTimer notStopped_;
    bool stopWanted_ = false;
    bool held_ = false; // stopped (or meant to be) with the robot held: SIGCONT resumes
    int interrupted_ = 0;
};

// The program's own events: a message (M117) on stderr; a pause (M0/M1) says the line's comment and waits with the
// robot held for Enter on stdin (a line; at its end of file the robot stays held: Ctrl-C aborts), or with
// --resume-on-pause goes on at once once the robot holds.
class ProgramPauses {
public:
    ProgramPauses(Waiter& w, JobStreamer& streamer, const Context& ctx, bool tty, bool resumeOnPause)
        : streamer_(streamer), ctx_(ctx), tty_(tty), resumeOnPause_(resumeOnPause),
          stdin_(STDIN_FILENO, QSocketNotifier::Read) {
        stdin_.setEnabled(false);
        QObject::connect(&streamer, &JobStreamer::programMessage, w.scope(), [this](quint64 line, const QString& text) {
            note(QStringLiteral("line %1: %2").arg(line).arg(text));
        });
        QObject::connect(&streamer, &JobStreamer::programPaused, w.scope(),
                         [this](quint64 line, const QString& code, const QString& text) { paused(line, code, text); });
        QObject::connect(&stdin_, &QSocketNotifier::activated, w.scope(), [this] { onStdin(); });
    }

private:
    void note(const QString& text) const { runNote(ctx_, tty_, text); }
    void paused(quint64 line, const QString& code, const QString& text) {
        const QString what = QStringLiteral("paused by the program in line %1 (%2)%3")
                                 .arg(line)
                                 .arg(code, text.isEmpty() ? QString() : QStringLiteral(": ") + text);
        if (resumeOnPause_) {
            note(what + QStringLiteral("; resuming (--resume-on-pause)"));
            resume();
            return;
        }
        note(what + QStringLiteral("; the robot holds: press Enter to resume (Ctrl-C aborts)"));
        stdin_.setEnabled(true);
    }
    void onStdin() {
        char buf[256];
        const ssize_t n = ::read(STDIN_FILENO, buf, sizeof buf);
        if (n <= 0) { // end of file: nothing will say resume
            stdin_.setEnabled(false);
            note(QStringLiteral("stdin is closed: the robot stays held (Ctrl-C aborts; --resume-on-pause goes on by "
                                "itself)"));
            return;
        }
        if (std::memchr(buf, '\n', std::size_t(n)) == nullptr)
            return;
        stdin_.setEnabled(false);
        note(QStringLiteral("resuming"));
        resume();
    }
    void resume() {
        if (const Result r = streamer_.resume(); !r)
            note(r.message());
    }

    JobStreamer& streamer_;
    const Context& ctx_;
    const bool tty_;
    const bool resumeOnPause_;
    QSocketNotifier stdin_;
};

// The job check refused the file: every offending line (exit 3), or why it could not be read (exit 1).
int refusedJob(Context& ctx, const JobStreamer& streamer, const Result& r) {
    const JobCheck& c = streamer.lastCheck();
    const int code = !c.fatal.isEmpty() ? int(kFailed) : int(kUnreachable);
    if (!ctx.json)
        return ctx.fail(code, r.message());
    QJsonArray problems;
    for (const JobProblem& p : c.problems)
        problems.append(QJsonObject{{"line", double(p.line)}, {"text", p.text}, {"reason", p.reason}});
    printJson({{"ok", false}, {"error", r.message()}, {"problems", problems}, {"exit", code}});
    return code;
}

// trace: run_trace's summary (null without --trace), tracedText its line.
int reportDone(const Context& ctx, const JobStreamer& streamer, const QJsonValue& trace, const QString& tracedText) {
    const JobProgress& p = streamer.progress();
    const JobCheck& c = streamer.lastCheck();
    if (!ctx.json && !tracedText.isEmpty())
        out(tracedText);
    return ctx.report({{"lines", double(p.linesTotal)},
                       {"commands", double(p.commandsDone)},
                       {"pathMm", p.pathTotalMm},
                       {"elapsedS", p.elapsedS},
                       {"estimatedS", c.estimateKnown ? QJsonValue(c.estimatedS) : QJsonValue(QJsonValue::Null)},
                       {"homingsNotEstimated", double(c.homings)},
                       {"trace", trace}},
                      QStringLiteral("done: %1 commands, %2 mm of path in %3 s")
                          .arg(p.commandsDone)
                          .arg(num(p.pathTotalMm, 1))
                          .arg(num(p.elapsedS, 1)));
}

// Streams the file with its bound, progress and job control; the record is kept unless it finished.
int stream(Context& ctx, const QString& file, const JobResumeRecord& next, const std::optional<JobResumeRecord>& record,
           const JobResumeStore& store, std::optional<RunTrace>& trace, bool resumeOnPause) {
    JobStreamer streamer(ctx.session.get());
    streamer.setJobTag(next.tag);
    streamer.setSkipCommands(next.commandsBefore);
    const bool tty = !ctx.json && ::isatty(STDOUT_FILENO);
    Waiter w(std::numeric_limits<int>::max()); // ~25 days: the bound is watchJobProgress's
    QTimer progressTick;
    QElapsedTimer sinceProgress;
    watchJobProgress(w, streamer, ctx, progressTick, sinceProgress);
    showProgress(w, streamer, ctx, tty);
    QObject::connect(&streamer, &JobStreamer::finished, w.scope(), [&](const JobProgress&) { w.done(kOk); });
    QObject::connect(&streamer, &JobStreamer::failed, w.scope(), [&](const QString& why, JobFailure kind) {
        w.done(kind == JobFailure::LinkLost ? kLinkLost : kRefused, why);
    });
    QObject::connect(&streamer, &JobStreamer::linkWaiting, w.scope(), [&](const QString& why) {
        if (!ctx.json)
            err(QStringLiteral("deltactl run: %1").arg(why));
    });
    ctx.session->setAutoReconnect(10000);
    const JobControl control(w, streamer, ctx, tty);
    ProgramPauses pauses(w, streamer, ctx, tty, resumeOnPause);
    QObject::connect(&streamer, &JobStreamer::started, w.scope(), [&](const JobCheck& c) {
        if (ctx.json)
            return;
        out(QStringLiteral("checked: %1 commands, %2 mm of path, robot time %3")
                .arg(c.commands)
                .arg(num(c.pathMm, 1))
                .arg(jobTimeText(c)));
        if (!c.startNote.isEmpty())
            err(QStringLiteral("deltactl run: %1").arg(c.startNote));
    });
    // The estimate needs what the firmware plans with (read when connecting).
    if (ctx.session->machineMotionPending()) {
        Waiter m(5000);
        QObject::connect(ctx.session.get(), &RobotSession::machineMotionChanged, m.scope(), [&] { m.done(kOk); });
        if (ctx.session->machineMotionPending())
            m.wait();
    }
    if (const Result r = streamer.runFile(file); !r) {
        if (trace)
            trace->discard(ctx);
        if (record)
            store.save(*record); // nothing of this run was sent: the record before stands
        else
            store.remove(next.sha256);
        return refusedJob(ctx, streamer, r);
    }
    const int code = w.wait();
    if (tty)
        std::fputc('\n', stdout);
    QJsonObject traced;
    QString traceError;
    const QString traceText = trace ? trace->finish(ctx, code, traced, traceError) : QString();
    if (!traceError.isEmpty() || (code != kOk && trace))
        err(QStringLiteral("deltactl run: %1").arg(traceError.isEmpty() ? traceText : traceError));
    if (code != kOk)
        return ctx.fail(code, w.message() + QStringLiteral("; the record of this run is kept: continue with "
                                                           "'deltactl run --resume %1'")
                                                .arg(file));
    store.remove(next.sha256);
    if (!traceError.isEmpty())
        return ctx.fail(kFailed, traceError);
    return reportDone(ctx, streamer, trace ? traced.value(QStringLiteral("trace")) : QJsonValue(QJsonValue::Null),
                      traceText);
}

// A robot that is not homed (or whose position is not reported) is homed first, and said so on stderr, unless the
// file homes it before its first move; with --no-home it is refused (exit 5) and nothing is sent. The job's check then
// starts from the homed position.
int homeFirst(Context& ctx, const QString& file, bool noHome) {
    QString error;
    const std::unique_ptr<JobSource> job = JobSource::fromFile(file, &error);
    if (!job)
        return ctx.fail(kFailed, error);
    const JobStart from = jobStart(*ctx.session, job.get());
    if (!from.homeFirst)
        return kOk;
    if (noHome)
        return ctx.fail(kRefused, QStringLiteral("%1 and --no-home was given: nothing sent; home it (deltactl home) "
                                                 "or run without --no-home")
                                      .arg(from.why));
    if (!ctx.json)
        err(QStringLiteral("deltactl run: %1: homing it first (G28)").arg(from.why));
    HomeFirst homing(ctx.session.get());
    const int limitMs = int(portable::protocol::kHomingLimitMs);
    Waiter w(limitMs + kMotionMarginMs, QStringLiteral("the homing before the job did not finish within %1 s (the "
                                                       "firmware's homing limit, %2 s, and %3 s)")
                                            .arg((limitMs + kMotionMarginMs) / 1000)
                                            .arg(limitMs / 1000)
                                            .arg(kMotionMarginMs / 1000));
    QObject::connect(&homing, &HomeFirst::ready, w.scope(), [&] { w.done(kOk); });
    QObject::connect(&homing, &HomeFirst::failed, w.scope(), [&](const QString& why, JobFailure kind) {
        w.done(kind == JobFailure::LinkLost ? kLinkLost : kRefused, why + QStringLiteral("; nothing of the job sent"));
    });
    if (const Result r = homing.start(); !r)
        return ctx.fail(refusalExit(r), r.message() + QStringLiteral("; nothing of the job sent"));
    if (const int c = waitOrStop(ctx, w); c != kOk)
        return c;
    if (!ctx.json)
        err(QStringLiteral("deltactl run: homed; %1").arg(positionText(*ctx.session)));
    return kOk;
}

} // namespace

int runRun(const QStringList& argv) {
    const Args args("run", argv, kDeviceValueOptions, kDeviceFlags);
    if (!args.parsed())
        return kUsage;
    if (!args.expectPositionals(1, "a G-code FILE"))
        return kUsage;
    const bool resume = args.flag("--resume"), restart = args.flag("--restart");
    const QString file = args.positionals().first();
    bool traceUsage = false;
    std::optional<RunTrace> trace = RunTrace::fromArgs(args, traceUsage);
    if (traceUsage)
        return kUsage;
    if (resume && restart) {
        err(QStringLiteral("deltactl run: --resume and --restart exclude each other"));
        return kUsage;
    }
    Context ctx;
    ctx.json = args.flag("--json");
    ctx.command = args.command();
    const JobResumeStore store;
    QByteArray sha;
    std::optional<JobResumeRecord> record;
    if (int c = loadRecord(ctx, file, resume, restart, store, sha, record); c != kOk)
        return c;
    if (int c = open(ctx, args); c != kOk)
        return c;
    if (trace)
        if (const int c = trace->check(ctx); c != kOk)
            return c;
    JobResumeRecord next;
    next.file = QFileInfo(file).absoluteFilePath();
    next.sha256 = sha;
    next.tag = JobResumeStore::newTag();
    next.firmware = ctx.session->firmware().firmwareName;
    if (resume)
        if (int c = resumeFrom(ctx, file, *record, next); c != kOk)
            return c;
    if (int c = homeFirst(ctx, file, args.flag("--no-home")); c != kOk)
        return c;
    if (trace)
        if (const int c = trace->start(ctx); c != kOk)
            return c;
    if (const Result s = store.save(next); !s) {
        if (trace)
            trace->discard(ctx);
        return ctx.fail(kFailed, s.message());
    }
    return stream(ctx, file, next, record, store, trace, args.flag("--resume-on-pause"));
}

} // namespace delta::cli
