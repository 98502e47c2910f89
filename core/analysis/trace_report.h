// A job's trace judged against the job: the G-code parsed from where the trace's first known position is (the
// robot's start), and core/analysis/contour_error run on the samples with a known position. What deltactl contour
// and the window's report both show. Plain C++, no Qt.
#pragma once

#include "core/analysis/contour_error.h"
#include "core/analysis/trace_csv.h"
#include "core/base/error.h"
#include "core/profile/robot_profile.h"

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace delta {

struct TraceJudgement {
    std::vector<TraceSample> samples;              // the rows with a known position, in order
    std::optional<ContourReport> report;           // set when judged
    std::vector<std::optional<double>> rowErrorMm; // per row: its sample's distance, unknown rows nullopt
    Error error; // why there is no report: no known position, the G-code does not parse, contourError's
    bool ok() const { return report.has_value(); }
};

// `source` names the G-code in errors.
TraceJudgement judgeTrace(std::string_view gcode, const std::string& source, const RobotProfile& profile,
                          const std::vector<TraceRow>& rows, const ContourOptions& options = {});

} // namespace delta
