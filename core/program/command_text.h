// The command text of a G-code line as the firmware gets it: comments, a leading N word and a trailing *checksum
// removed. Pure functions on bytes, shared by the job check (core/program/job_check.h) and device/.
#pragma once

#include <string>
#include <string_view>

namespace delta {

// A G-code line as it is sent: comment (';' to the end, and '(...)') removed, whitespace trimmed.
// Empty when nothing is left.
std::string cleanCommand(std::string_view line);

// The command that goes on the wire for a job's source line: cleanCommand, then a leading N word and
// a trailing *checksum (files exported with Marlin framing) removed.
std::string jobCommand(std::string_view line);

} // namespace delta
