// CamLines: a G-code source line as CAM, laser and plotter tools write it, turned into the canonical lines the
// firmware runs (one command a line, core/portable/command_rules.h), in the RS-274 order of execution
// (core/portable/gcode_modal.h), with what the streamer must do itself (a pause, a message, the end).
//
// Several words of different modal groups on one line ("G17 G21 G90 G94", "G90 G0 X1 Y1", "M3 M8"), modal motion
// (coordinates alone continue G0..G3), F and S alone, padded numbers ("G0 Z  15.000"), lower case, N words and
// *checksums, '%' delimiters and a UTF-8 byte order mark are read; work offsets (G92, G54..G59, the paper height)
// are applied, so the canonical lines are in robot coordinates; spindle/laser/pen commands go through the job's
// ToolMapping; codes that mean nothing here are dropped and counted. The job check (core/program/job_check.h) and
// the streaming pass both read a job through one CamLines, so what the check passes is what is sent. Qt-free.
#pragma once

#include "core/program/tool_mapping.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace delta {

// What the job's options say about a CAM file.
struct CamOptions {
    ToolMapping tool; // M3/M4/M5/S (default: ignored)
    // The robot Z [mm] of the file's Z 0 ("set this as the paper height"): G54's Z offset, in effect from the start.
    std::optional<double> paperZMm;
    // G54..G59: robot = program + offset. G54 unset: (0, 0, paperZMm or 0). G55..G59 unset: refused.
    std::array<std::optional<Eigen::Vector3d>, 6> workOffsetsMm{};
};

// What the streamer does after a line's canonical commands have run.
struct CamEvent {
    enum class Kind {
        None,
        Pause,   // M0/M1: hold the feed until the user resumes; `text` is the line's comment (may be empty)
        Message, // M117: show `text`
        End,     // M2/M30: the job ends here; no later line is sent
    };
    Kind kind = Kind::None;
    std::string text;
    std::string code; // "M0", "M1", "M117", "M2", "M30"
};

// One source line, normalised.
struct CamLine {
    std::vector<std::string> commands; // the canonical lines, in order of execution (an arc still as G2/G3)
    CamEvent event;                    // after the commands
    std::string problem;               // the line is refused: "column 5: G18: ..." (then no commands, no event)
    std::string ignored;               // the codes of this line that mean nothing here: "M8", "T1 M6" (empty: none)
    bool afterEnd = false;             // a line after M2/M30 that has a command: not sent
};

// What a job's normalising found, for the check's report.
struct CamReport {
    std::vector<std::pair<std::string, std::uint64_t>> ignored; // "M8" × 26, in order of first appearance
    std::vector<std::pair<std::string, std::uint64_t>> mapped;  // "M3 S90 → M280 P0 S90" × 12 (the tool mapping)
    std::uint64_t endLine = 0;                                  // the M2/M30 line (0: none)
    std::uint64_t linesAfterEnd = 0;                            // lines with commands after it (not sent)
    std::uint64_t pauses = 0, messages = 0;
    std::string ignoredText() const; // "ignored: 26× M8, 1× T1 M6" (empty when nothing was)
    std::string mappedText() const;  // "mapped: 12× M3 S90 → M280 P0 S90, ..." (empty when nothing was)
    std::string endText() const;     // "program end M30 at line 80; 3 lines after it not sent" (empty: no end)
};

class CamLines {
public:
    // `startMm`: the effector before the first line (robot frame); `homeMm`: where G28 leaves it.
    CamLines(CamOptions options, const Eigen::Vector3d& startMm, const Eigen::Vector3d& homeMm);

    // Normalises source line `lineNo` (1-based; every line passes through here in order: the modal state).
    CamLine line(std::string_view source, std::uint64_t lineNo);

    const CamReport& report() const { return report_; }
    const CamOptions& options() const { return opt_; }
    // The modal state after the lines so far.
    bool ended() const { return ended_; }
    bool relative() const { return relative_; }
    const Eigen::Vector3d& positionMm() const { return pos_; } // robot frame (G92 and work offsets applied)
    Eigen::Vector3d offsetMm() const;                          // robot = program + offset, now

    struct Parsed; // one line's words (public for the scan's helpers)

private:
    bool scan(std::string_view text, Parsed& p, std::string& problem) const;
    void execute(Parsed& p, CamLine& out);
    bool alone(const Parsed& p, CamLine& out) const;
    std::string codeProblem(const Parsed& p) const;
    std::string paramProblem(const Parsed& p) const;
    void runCode(const Parsed& p, std::size_t command, CamLine& out, bool& machine);
    void setPosition(const Parsed& p, std::uint32_t column, CamLine& out);
    static std::string withWords(const Parsed& p, std::string code, const char* letters);
    void spindle(Parsed& p, CamLine& out);
    void motion(Parsed& p, CamLine& out, bool machine);
    std::string axisText(const Parsed& p, bool machine);
    std::vector<std::string> pen(bool down);
    void addIgnored(const std::string& key);
    void addMapped(const std::string& from, const std::vector<std::string>& to);

    CamOptions opt_;
    Eigen::Vector3d pos_, home_;
    Eigen::Vector3d g92_{0, 0, 0};
    int workOffset_ = 0; // G54 + n
    bool relative_ = false;
    int motion_ = -1;        // the modal motion (G0..G3 as 0..3), −1 before any
    std::string feed_;       // the modal F as written ("" before any)
    std::string feedSent_;   // the F the firmware last got (on a G1/G2/G3 line)
    double spindleS_ = -1;   // the modal S (−1 before any)
    bool spindleOn_ = false; // M3/M4 in effect
    bool penDown_ = false;   // the mapping put the pen down
    bool ended_ = false;
    CamReport report_;
};

} // namespace delta
