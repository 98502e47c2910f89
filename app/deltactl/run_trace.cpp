// deltactl run's trace: started before the job, stopped after it, written as the trace file (run_trace.h).
#include "app/deltactl/run_trace.h"

#include "core/base/atomic_file.h"

namespace delta::cli {

using namespace delta::device;

std::optional<RunTrace> RunTrace::fromArgs(const Args& args, bool& usage) {
    usage = false;
    const std::optional<QString> file = args.value("--trace");
    const std::optional<QString> hz = args.value("--trace-hz");
    if (!file) {
        if (hz) {
            usage = true;
            err(QStringLiteral("deltactl run: --trace-hz needs --trace FILE.csv"));
        }
        return std::nullopt;
    }
    RunTrace t;
    t.file_ = *file;
    if (hz) {
        bool ok = false;
        t.hz_ = hz->toInt(&ok);
        if (!ok || *t.hz_ < 1 || *t.hz_ > TraceRecorder::maxHz()) {
            usage = true;
            err(QStringLiteral("deltactl run: --trace-hz must be a whole number from 1 to %1, got '%2'")
                    .arg(TraceRecorder::maxHz())
                    .arg(*hz));
            return std::nullopt;
        }
    }
    return t;
}

int RunTrace::check(Context& ctx) const {
    if (!TraceRecorder::supported(ctx.session->firmware()))
        return ctx.fail(kRefused, QStringLiteral("cannot trace: the firmware (%1) has no trace (no Cap:TRACE in its "
                                                 "M115); nothing sent. Run without --trace")
                                      .arg(ctx.session->firmware().firmwareName));
    return kOk;
}

int RunTrace::start(Context& ctx) {
    recorder_ = std::make_shared<TraceRecorder>(ctx.session.get());
    const int hz = hz_ ? *hz_ : TraceRecorder::defaultHz(ctx.session->firmware(), kDefaultHz);
    if (!hz_ && hz < kDefaultHz)
        err(QStringLiteral("deltactl run: tracing at %1 Hz, the highest this firmware takes").arg(hz));
    Waiter w(10000, QStringLiteral("the firmware did not answer the trace's start within 10 s"));
    if (const Result r = recorder_->start(hz, [&w](const QString& e) { w.done(e.isEmpty() ? int(kOk) : kRefused, e); });
        !r)
        return ctx.fail(refusalExit(r), r.message());
    if (const int c = w.wait(); c != kOk)
        return ctx.fail(c, w.message());
    return kOk;
}

// Stops the trace when the link is up; what went wrong, or "".
QString RunTrace::stop(Context& ctx) {
    const LineProtocol* p = ctx.session->protocol();
    if (!p || p->state() != LineProtocol::State::Ready)
        return QStringLiteral("the link is down: the trace was not stopped, samples after the link dropped are "
                              "missing");
    Waiter w(10000, QStringLiteral("the firmware did not answer the trace's stop within 10 s"));
    if (const Result r = recorder_->stop([&w](const QString& e) { w.done(e.isEmpty() ? int(kOk) : kRefused, e); }); !r)
        return r.message();
    return w.wait() == kOk ? QString() : w.message();
}

void RunTrace::discard(Context& ctx) {
    if (recorder_)
        stop(ctx);
    recorder_.reset();
}

QString RunTrace::finish(Context& ctx, int jobCode, QJsonObject& json, QString& error) {
    if (!recorder_)
        return {};
    const QString stopNote = stop(ctx);
    const TraceSequence& seq = recorder_->sequence();
    if (const std::string e = saveFileAtomically(file_.toStdString(), traceCsv(recorder_->rows())); !e.empty())
        error = QString::fromStdString(e);
    json.insert(QStringLiteral("trace"),
                QJsonObject{{"file", file_},
                            {"written", error.isEmpty()},
                            {"periodMs", recorder_->periodMs()},
                            {"samples", double(seq.received())},
                            {"lost", double(seq.lost())},
                            {"gaps", double(seq.gaps())},
                            {"largestGap", double(seq.largestGap())},
                            {"unknownPositions", double(recorder_->unknownPositions())},
                            {"malformed", double(recorder_->malformed())},
                            {"stopError", stopNote.isEmpty() ? QJsonValue(QJsonValue::Null) : QJsonValue(stopNote)},
                            {"jobFinished", jobCode == kOk}});
    QString text = QStringLiteral("trace: %1: %2").arg(file_, recorder_->summary());
    if (jobCode != kOk)
        text += QStringLiteral(" (the job did not finish: the trace ends where it stopped)");
    if (!stopNote.isEmpty())
        text += QStringLiteral("; %1").arg(stopNote);
    return text;
}

} // namespace delta::cli
