// The trace file (deltactl run --trace FILE.csv): a header row, then one row per sample received.
//
//   t_s,x_mm,y_mm,z_mm,count_a,count_b,count_c,set_a,set_b,set_c
//
// t_s: when the sample was taken, k × P / 1000 from the trace's start (k its index, P the firmware's
// period); x_mm y_mm z_mm: the effector's position from the forward kinematics of the measured
// counts, all three empty when it is unknown (the robot was not homed, or the links cannot meet at
// those counts), never 0; count_*: the measured encoder counts; set_*: the firmware's set points
// [counts]. Lost samples have no row: their times are missing from t_s. Plain C++, no Qt.
#pragma once

#include "core/analysis/contour_error.h"
#include "core/base/error.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace delta {

struct TraceRow {
    double tS = 0;
    std::optional<Eigen::Vector3d> posMm; // unknown: not homed, or no FK solution
    std::array<std::int32_t, 3> counts{};
    std::array<std::int32_t, 3> setpoints{};
};

// The header row, without its '\n'.
const char* traceCsvHeader();
// One row with its '\n' (times to 0.1 ms, positions to 0.1 µm).
void appendTraceCsvRow(std::string& out, const TraceRow& row);
// The whole file: the header and every row.
std::string traceCsv(const std::vector<TraceRow>& rows);

struct TraceCsvRead {
    std::vector<TraceRow> rows;
    Error error; // set (why non-empty) when the file was refused: file, line, field and why
    bool ok() const { return error.why.empty(); }
};
// Reads a trace file; the header must be the one above; every row must have its ten fields, a
// finite time after the previous row's, x y z all three numbers or all three empty, and whole
// counts. A refused file gives no rows.
TraceCsvRead readTraceCsv(const std::string& text, const std::string& file);
TraceCsvRead readTraceCsvFile(const std::string& path);

// The rows whose position is known, as contourError's samples.
std::vector<TraceSample> knownSamples(const std::vector<TraceRow>& rows);

} // namespace delta
