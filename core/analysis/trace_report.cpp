// A job's trace judged against the job (trace_report.h).
#include "core/analysis/trace_report.h"

#include "core/program/gcode_parser.h"
#include "core/program/program_validation.h"

namespace delta {

TraceJudgement judgeTrace(std::string_view gcode, const std::string& source, const RobotProfile& profile,
                          const std::vector<TraceRow>& rows, const ContourOptions& options) {
    TraceJudgement j;
    j.samples = knownSamples(rows);
    if (j.samples.empty()) {
        j.error = Error{"", 0, 0, "trace",
                        "no sample with a known position (" + std::to_string(rows.size()) +
                            " rows; x_mm, y_mm, z_mm are empty while the robot is not homed): nothing to compare"};
        return j;
    }
    GcodeOptions o = gcodeOptionsFor(profile);
    o.startMm = j.samples.front().posMm;
    GcodeParse p = parseGcode(gcode, o);
    if (!p.ok()) {
        j.error = Error{source, 0, 0, "", p.errorText()};
        return j;
    }
    ContourResult r = contourError(p.program, j.samples, options);
    if (!r.ok()) {
        j.error = r.error;
        return j;
    }
    j.report = std::move(r.report);
    j.rowErrorMm.reserve(rows.size());
    std::size_t k = 0;
    for (const TraceRow& row : rows)
        j.rowErrorMm.push_back(row.posMm ? std::optional<double>(j.report->samples[k++].distanceMm) : std::nullopt);
    return j;
}

} // namespace delta
