// G-code writer: core::Program to the text dialect that GcodeParser reads (docs/gcode.md).
#pragma once

#include "core/program/program.h"

#include <iosfwd>
#include <string>

namespace delta {

struct GcodeWriteOptions {
    int decimals = 3;         // coordinates and angles; feeds are written in mm/min with the same decimals
    bool header = true;       // start with "G21" and "G90" (millimetres, absolute)
    bool lineNumbers = false; // "N<n> ... *<checksum>" on every line (Marlin framing)
};

// Writes the program; the first move and the first move after a G28 give all three axes, later
// moves only the axes that change, F only when the feed changes.
void writeGcode(std::ostream& out, const Program& program, const GcodeWriteOptions& options = {});
std::string toGcode(const Program& program, const GcodeWriteOptions& options = {});

// Marlin's line checksum: XOR of the bytes.
unsigned gcodeChecksum(std::string_view text);

} // namespace delta
