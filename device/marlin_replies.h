// The report lines of a stock Marlin 2.x delta as they come over its serial port
// (../shared/reference/marlin-2.1-delta-replies.txt): pure parsers, tested alone.
#pragma once

#include "device/robot_reports.h"

#include <QString>

namespace delta::device::marlin {

// M114 and the report after G28: "X:0.00 Y:0.00 Z:250.00 Count A:35497B:35497C:35497", with an
// "E:0.00" word when the build has an extruder; the delta's carriage counts are glued together.
// cartesianKnown is set when X, Y and Z read (a Marlin prints them homed or not: the session decides).
bool parsePosition(const QString& line, RobotPosition& out);

// "Reporting endstop status": the line M119's switch lines follow.
inline constexpr const char* kSwitchHeader = "Reporting endstop status";
// One M119 line of a delta's top endstops: "x_max: open", "y_max: TRIGGERED" → column 0..2 (towers
// X, Y, Z = our columns A, B, C) and whether it is triggered. Other endstops (min, probe) are no column's.
bool parseSwitchLine(const QString& line, int& column, bool& triggered);

// "echo:Unknown command: \"M1104 C0 D5\"" → "Unknown command: \"M1104 C0 D5\""; empty for any other line.
QString unknownCommand(const QString& line);

// "Error:Printer halted. kill() called!": the firmware stopped (M112, a kill) and answers nothing until reset.
bool isHalted(const QString& errorText);

} // namespace delta::device::marlin
