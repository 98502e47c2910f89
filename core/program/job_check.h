// The job check: a G-code job read once as a stream before its first byte goes to the robot. Every line the
// firmware (core/portable/command_rules.h) or the workspace would refuse is reported with its line; the path length
// and the robot's time (JobTime: the firmware's planner with the limits it reported) are totalled. JobParse, the
// per-line parse and costing behind it, also serves the streaming pass (device/job_wire.h): an arc goes on the wire
// as the parser's chords. Qt-free.
#pragma once

#include "core/kinematics/kinematics.h"
#include "core/profile/robot_profile.h"
#include "core/program/cam_lines.h"
#include "core/program/gcode_parser.h"
#include "core/program/job_time.h"
#include "core/program/program.h"

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace delta {

// A job's lines, read as a stream (never loaded whole).
class JobLines {
public:
    virtual ~JobLines();
    // The next line without its end of line; false at the end (or after a read error, see error()).
    virtual bool next(std::string& line) = 0;
    // Back to the first line; false when the lines cannot be read again.
    virtual bool rewind() = 0;
    // A read error (an I/O failure), if any.
    virtual std::string error() const { return {}; }
    std::string name; // for messages: the file's path, "editor", ...
};

// The lines of a text in memory ('\n' ends a line, a '\r' before it is dropped).
class JobTextLines final : public JobLines {
public:
    explicit JobTextLines(std::string text, std::string sourceName = {});
    bool next(std::string& line) override;
    bool rewind() override;

private:
    std::string text_;
    std::size_t pos_ = 0;
};

struct JobLineProblem {
    std::uint64_t line = 0; // 1-based source line (0: the job as a whole)
    std::string text;       // the line as read (shortened, non-text bytes as '?')
    std::string reason;
    std::string toString() const; // "line 12: 'G1 X300': (300, 0, 100) is outside the workspace: ..."
};

// What the check found.
struct JobCheckResult {
    std::string fatal;                    // the job cannot be read at all (missing, binary, ...)
    std::vector<JobLineProblem> problems; // the first maxProblems offending lines
    std::uint64_t problemCount = 0;       // all of them
    std::uint64_t sourceLines = 0;
    std::uint64_t commands = 0; // commands that go on the wire (an arc's chords and the G91/G90 around them counted)
    double pathMm = 0;
    // The robot's time for the job (JobTime: the firmware's planner with the limits it reported), when
    // estimateKnown; G28 homings are not in it. Unknown (the firmware's limits were not read): estimateUnknown
    // says why.
    double estimatedS = 0;
    bool estimateKnown = false;
    std::string estimateUnknown;
    std::uint64_t homings = 0;
    std::shared_ptr<const JobTime> time; // the plan behind estimatedS (remainingS from a line)
    CamReport cam; // what the normaliser ignored and mapped, the pauses and messages, the program end
    bool ok() const { return fatal.empty() && problemCount == 0; }
    std::string text() const; // the fatal error and every stored problem, one a line
    // The report of the CAM subset, one a line: "ignored: 26× M8, 1× T1 M6", "mapped: ...", "program end at line
    // 80; ...", "2 pauses (M0/M1), 1 message (M117)". Empty when there is nothing to say.
    std::string camText() const;
};

// The check's robot time for a message: "about 3:20", "about 3:20 plus 1 homing (not estimated)", or
// "time unknown: <why>".
std::string jobTimeText(const JobCheckResult& check);

// What the check and the time estimate work with.
struct JobCheckModel {
    std::optional<MachineMotion> motion; // the firmware's motion limits (RobotSession::machineMotion)
    std::string motionUnknown;           // why they are not known, when not
    std::size_t maxProblems = 200;
    std::size_t maxCommandBytes = 0; // the longest command a wire line takes (0: no limit)
    CamOptions cam;                  // the tool mapping, the paper height and the work offsets of the job
};

// Checks a job in one streaming pass. `startMm` is where the effector is before the job. `progress`, when given,
// is called every kCheckProgressLines source lines with the lines read so far; returning false cancels the check
// (its fatal then says so).
inline constexpr std::uint64_t kCheckProgressLines = 65536;
JobCheckResult checkJob(JobLines& lines, const RobotProfile& profile, const Eigen::Vector3d& startMm,
                        const JobCheckModel& model = {}, const std::function<bool(std::uint64_t)>& progress = {});

// Why the firmware would refuse a wire command for its words alone, by its own rules (core/portable/command_rules.h):
// "field P: G4: dwell must be 0..3600 s"; empty when it passes.
std::string firmwareRefusal(const std::string& command);

// One source line after another: normalised into canonical lines (CamLines: one command a line, offsets and the tool
// mapping applied), each parsed (core's GcodeParser, the job's modal state), costed and, when checking, validated
// by the firmware's rules and against the workspace; the robot's time planned when asked. Every source line of the
// job passes through line() in order.
class JobParse {
public:
    JobParse(const RobotProfile& profile, const Eigen::Vector3d& startMm, const JobCheckModel& model,
             bool timed = false);

    struct LineCost {
        double pathMm = 0;
        std::string problem;                  // the first problem of this line (checking only)
        std::vector<std::string> commands;    // what goes on the wire for the line, in order (arcs as chords)
        std::vector<std::string> arcCommands; // the last arc of the line: the G1 chords that go instead
        CamEvent event;                       // what the streamer does after the commands (M0/M1, M117, M2/M30)
        std::string ignored;                  // the line's codes that mean nothing here ("T1 M6")
        bool afterEnd = false;                // a line after M2/M30: nothing is sent
    };
    // Parses one source line and costs (and, when `check`, validates) its steps.
    LineCost line(std::string_view text, bool check);
    // The plan of the robot's time (timed, and the firmware's limits known), else null.
    const std::shared_ptr<JobTime>& time() const { return time_; }
    // The normaliser's report and modal state (its position: the robot frame, offsets applied).
    const CamLines& cam() const { return cam_; }

private:
    void wireLine(const std::string& command, std::string_view source, LineCost& cost, bool check);
    void costSteps(LineCost& cost, bool check);
    std::string workspaceProblem(const Eigen::Vector3d& target) const;
    std::vector<std::string> chords(const Eigen::Vector3d& start) const;

    Kinematics kin_;
    CamLines cam_;
    GcodeParser parser_;
    Program steps_;
    Eigen::Vector3d pos_, home_;
    std::size_t storedErrors_ = 0;
    std::uint64_t lineNo_ = 0;
    std::size_t maxCommandBytes_ = 0;
    std::shared_ptr<JobTime> time_; // the check's: the firmware's planner over the job
};

} // namespace delta
