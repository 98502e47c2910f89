// deltactl run --trace FILE.csv [--trace-hz N]: the firmware's trace (M1109, Cap:TRACE) recorded while the
// job runs and written as the trace file (core/analysis/trace_csv.h), atomically, with the lost samples
// in the run's summary.
#pragma once

#include "app/deltactl/device_context.h"
#include "device/trace_recorder.h"

#include <QJsonObject>
#include <QString>

#include <memory>
#include <optional>

namespace delta::cli {

class RunTrace {
public:
    static constexpr int kDefaultHz = 100;
    // --trace FILE and --trace-hz N from the command line: nullopt without --trace; `usage` set
    // (and printed) for a bad --trace-hz or a --trace-hz without --trace.
    static std::optional<RunTrace> fromArgs(const Args& args, bool& usage);

    // After connecting, before anything is sent: refuses (kRefused) a firmware without Cap:TRACE.
    int check(Context& ctx) const;
    // Starts the trace and waits for the firmware's answer (its period); kOk or the failure's code (printed).
    int start(Context& ctx);
    // Stops the trace (when the link is up) and writes the file; `jobCode` is how the job ended. Adds
    // "trace" to `json` and returns the line for a person; a write failure is in `error`.
    QString finish(Context& ctx, int jobCode, QJsonObject& json, QString& error);
    // The job was refused before any of it was sent: stops the trace, writes no file.
    void discard(Context& ctx);

    const QString& file() const { return file_; }

private:
    QString stop(Context& ctx);

    QString file_;
    std::optional<int> hz_; // --trace-hz; without it kDefaultHz, or the firmware's highest if lower
    std::shared_ptr<device::TraceRecorder> recorder_;
};

} // namespace delta::cli
