// JobWire: a job's source lines as the commands that go on the wire while it streams. Comments, N words and
// checksums removed (jobCommand), an arc as the parser's chords (JobParse: the firmware has no G2/G3), each command
// with its share of the line's path and the time the firmware may take over it (LineProtocol's bounds).
#pragma once

#include "core/program/job_check.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace delta::device {

struct WireCommand {
    std::string text;
    double pathMm = 0;      // its share of the source line's path
    double runS = 0;        // the time the firmware may take over it (0: unknown)
    bool lastOfLine = true; // the last command of its source line
};

// A source line on the wire: its commands, then what the streamer does (core/program/cam_lines.h): a program pause
// (M0/M1) ends with an M400 of its own (its reply: the robot finished every move before the pause), a message
// (M117) and the program end (M2/M30) have no commands; a line after the end has neither.
struct WireLine {
    std::vector<WireCommand> commands;
    CamEvent event;
};

class JobWire {
public:
    // `plan`: the check's plan of the robot's time (null when the firmware's limits were not known).
    JobWire(const RobotProfile& profile, const Eigen::Vector3d& startMm, const JobCheckModel& model,
            std::shared_ptr<const JobTime> plan);
    // The commands of source line `lineNo` (none for a blank or comment line) and its event. Every line passes
    // through here in order: the parse keeps the job's modal state.
    WireLine line(const std::string& text, std::uint64_t lineNo);

private:
    JobParse parse_;
    std::shared_ptr<const JobTime> plan_;
};

} // namespace delta::device
