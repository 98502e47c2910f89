// The job check: one streaming pass of parsing, costing and validating, by the firmware's rules and the workspace.
#include "core/program/job_check.h"

#include "core/base/number_format.h"
#include "core/portable/command_rules.h"
#include "core/program/command_text.h"
#include "core/program/program_validation.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace delta {

JobLines::~JobLines() = default;

JobTextLines::JobTextLines(std::string text, std::string sourceName) : text_(std::move(text)) {
    name = std::move(sourceName);
}

bool JobTextLines::next(std::string& line) {
    if (pos_ >= text_.size())
        return false;
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string::npos)
        end = text_.size();
    line.assign(text_, pos_, end - pos_);
    pos_ = end + 1;
    while (!line.empty() && line.back() == '\r')
        line.pop_back();
    return true;
}

bool JobTextLines::rewind() {
    pos_ = 0;
    return true;
}

std::string JobLineProblem::toString() const {
    if (line == 0)
        return reason;
    return text.empty() ? "line " + std::to_string(line) + ": " + reason
                        : "line " + std::to_string(line) + ": '" + text + "': " + reason;
}

std::string JobCheckResult::text() const {
    std::string out;
    auto add = [&out](const std::string& s) {
        if (!out.empty())
            out += '\n';
        out += s;
    };
    if (!fatal.empty())
        add(fatal);
    for (const JobLineProblem& p : problems)
        add(p.toString());
    if (problemCount > problems.size())
        add("... and " + std::to_string(problemCount - problems.size()) + " more");
    return out;
}

std::string JobCheckResult::camText() const {
    std::string out;
    for (const std::string& s : {cam.ignoredText(), cam.mappedText(), cam.endText()})
        if (!s.empty())
            out += (out.empty() ? "" : "\n") + s;
    if (cam.pauses + cam.messages > 0)
        out += (out.empty() ? "" : "\n") + std::to_string(cam.pauses) + (cam.pauses == 1 ? " pause" : " pauses") +
               " (M0/M1), " + std::to_string(cam.messages) + (cam.messages == 1 ? " message" : " messages") + " (M117)";
    return out;
}

std::string jobTimeText(const JobCheckResult& check) {
    if (!check.estimateKnown)
        return "time unknown: " + check.estimateUnknown;
    std::string t = "about " + formatDuration(check.estimatedS);
    if (check.homings > 0)
        t += " plus " + (check.homings == 1 ? std::string("1 homing") : std::to_string(check.homings) + " homings") +
             " (not estimated)";
    return t;
}

namespace {

// A number in a message as Qt's %g shows it (6 significant digits).
std::string g(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

std::string hexByte(unsigned char u) {
    char buf[8];
    std::snprintf(buf, sizeof buf, "%02x", unsigned(u));
    return buf;
}

bool isTextByte(unsigned char u) {
    return u == '\t' || u == '\r' || (u >= 0x20 && u < 0x7F);
}

// The line for a message: at most 80 bytes, each that is not printable ASCII as '?'.
std::string shortText(std::string_view line) {
    std::string t(line.substr(0, 80));
    for (char& ch : t)
        if (static_cast<unsigned char>(ch) < 0x20 || static_cast<unsigned char>(ch) >= 0x7F)
            ch = '?';
    return line.size() > 80 ? t + "..." : t;
}

int nonTextByte(std::string_view line) {
    for (std::size_t i = 0; i < line.size(); ++i)
        if (!isTextByte(static_cast<unsigned char>(line[i])))
            return int(i);
    return -1;
}

// A command the firmware runs only once the moves before it have ended (so its planner drains):
// M400 and M18/M84 (which wait for the runners to settle as well: Wait::Settled), G92 (Wait::Ended).
// G4 and G28 are program steps, JobTime knows them.
enum class Wait { None, Ended, Settled };
Wait waitsForMotion(const std::string& cmd) {
    if (cmd.size() < 2 || !std::isdigit(static_cast<unsigned char>(cmd[1])))
        return Wait::None;
    const char letter = char(std::toupper(static_cast<unsigned char>(cmd[0])));
    const long code = std::strtol(cmd.c_str() + 1, nullptr, 10);
    if (letter == 'G' && code == 92)
        return Wait::Ended;
    if (letter == 'M' && (code == 400 || code == 18 || code == 84))
        return Wait::Settled;
    return Wait::None;
}

} // namespace

std::string firmwareRefusal(const std::string& cmd) {
    namespace rules = portable::rules;
    portable::Words w;
    const portable::ParseResult parsed = portable::parseWords(cmd.c_str(), w);
    if (parsed.error != portable::ParseError::None) {
        std::string why = std::string("the firmware cannot read it: ") + portable::parseErrorText(parsed.error);
        if (parsed.letter >= 0x20 && parsed.letter < 0x7F)
            why += std::string(" at '") + char(parsed.letter) + "'";
        return why;
    }
    const std::string command = char(w.letter) + std::to_string(w.code);
    const rules::Refusal r = rules::wordRefusal(w);
    switch (r.rule) {
    case rules::Rule::None:
        return {};
    case rules::Rule::UnknownCommand:
        if (command == "G20")
            return "G20 (inches): the firmware works in millimetres only (G21)";
        return "the firmware does not know " + command;
    case rules::Rule::UnexpectedWord:
        return std::string("field ") + char(r.field) + ": not a parameter of " + command + " in the firmware";
    case rules::Rule::Range:
        return std::string("field ") + char(r.field) + ": " + r.text;
    }
    return {};
}

// ---- the per-line parse and costing -------------------------------------------------------------

JobParse::JobParse(const RobotProfile& profile, const Eigen::Vector3d& startMm, const JobCheckModel& model, bool timed)
    : kin_(profile), cam_(model.cam, startMm, homePositionMm(profile)), parser_([&] {
          GcodeOptions o = gcodeOptionsFor(profile);
          o.startMm = startMm;
          o.keepComments = false;
          o.maxErrors = model.maxProblems;
          return o;
      }()),
      pos_(startMm), home_(homePositionMm(profile)), maxCommandBytes_(model.maxCommandBytes) {
    if (timed && model.motion)
        time_ = std::make_shared<JobTime>(*model.motion, startMm, home_);
}

JobParse::LineCost JobParse::line(std::string_view text, bool check) {
    LineCost cost;
    CamLine cam = cam_.line(text, ++lineNo_);
    cost.event = std::move(cam.event);
    cost.ignored = std::move(cam.ignored);
    cost.afterEnd = cam.afterEnd;
    if (!cam.problem.empty()) {
        if (check)
            cost.problem = std::move(cam.problem);
        return cost;
    }
    for (const std::string& command : cam.commands)
        wireLine(command, text, cost, check);
    return cost;
}

namespace {

// A parser error on a canonical line, for the source line: its column there when the source holds the canonical
// line as it is, else the canonical line named.
std::string parserProblem(const GcodeError& e, const std::string& command, std::string_view source) {
    if (const std::size_t at = source.find(command); at != std::string_view::npos)
        return "column " + std::to_string(e.column + at) + ": " + e.reason;
    return "sent as '" + command + "': column " + std::to_string(e.column) + ": " + e.reason;
}

} // namespace

// One canonical line: parsed, timed, costed and (checking) judged by the firmware's rules; an arc as its chords.
void JobParse::wireLine(const std::string& command, std::string_view source, LineCost& cost, bool check) {
    const Eigen::Vector3d arcStart = pos_;
    const std::size_t errorsBefore = parser_.errorCount();
    parser_.feedLine(command, static_cast<std::uint32_t>(lineNo_));
    const bool arc = parser_.lastLineArc(); // the parser's modal motion decides, as it does for the geometry
    if (check && cost.problem.empty() && parser_.errorCount() > errorsBefore)
        cost.problem = parser_.errors().size() > storedErrors_ ? parserProblem(parser_.errors().back(), command, source)
                                                               : "G-code error";
    storedErrors_ = parser_.errors().size();
    parser_.drainInto(steps_);
    if (time_) {
        for (const Step& s : steps_.steps)
            time_->add(s);
        if (const Wait w = waitsForMotion(command); w != Wait::None)
            time_->waitForMotion(w == Wait::Settled);
    }
    costSteps(cost, check);
    if (arc) {
        cost.arcCommands = chords(arcStart);
        cost.commands.insert(cost.commands.end(), cost.arcCommands.begin(), cost.arcCommands.end());
    } else {
        if (check && cost.problem.empty() && maxCommandBytes_ > 0 && command.size() > maxCommandBytes_)
            cost.problem = std::to_string(command.size()) +
                           " bytes without comments: longer than a wire line allows (" +
                           std::to_string(maxCommandBytes_) + ")";
        if (check && cost.problem.empty()) // what goes on the wire as it is: the firmware's rules
            cost.problem = firmwareRefusal(command);
        cost.commands.push_back(command);
    }
    steps_.steps.clear();
    steps_.texts.clear();
}

void JobParse::costSteps(LineCost& cost, bool check) {
    for (const Step& s : steps_.steps) {
        switch (s.kind) {
        case StepKind::Move:
        case StepKind::PenDown:
        case StepKind::PenUp:
            cost.pathMm += (s.target - pos_).norm();
            if (check && cost.problem.empty())
                cost.problem = workspaceProblem(s.target);
            pos_ = s.target;
            break;
        case StepKind::Home:
            pos_ = home_;
            break;
        case StepKind::Dwell:
            break;
        case StepKind::GripperClose:
        case StepKind::GripperOpen:
            if (check && cost.problem.empty() && !(s.angleDeg >= 0 && s.angleDeg <= 180))
                cost.problem = "gripper angle " + g(s.angleDeg) + "\u00b0 is outside 0..180\u00b0";
            break;
        case StepKind::Comment:
            break;
        }
    }
}

// The move from pos_ to `target`: its end in the workspace, and (from a reachable start) its whole segment.
std::string JobParse::workspaceProblem(const Eigen::Vector3d& target) const {
    const ReachCheck end = kin_.check(target);
    if (!end.ok())
        return "(" + g(target.x()) + ", " + g(target.y()) + ", " + g(target.z()) +
               ") is outside the workspace: " + end.message;
    if (kin_.check(pos_).ok()) {
        const SegmentCheck seg = kin_.checkSegment(pos_, target);
        if (!seg.ok)
            return seg.message;
    }
    return {};
}

// The parser's chords of an arc as relative G1 moves (the G92 offsets cancel out in a difference). Each delta is the
// difference of the rounded offsets from the arc's start, so the rounding does not add up: the last chord ends on the
// rounded arc end. The program's G90 is restored after them.
std::vector<std::string> JobParse::chords(const Eigen::Vector3d& start) const {
    std::vector<std::string> out;
    out.emplace_back("G91");
    Eigen::Vector3d sentMm(0, 0, 0);
    for (const Step& s : steps_.steps) {
        if (!s.isMove())
            continue;
        const Eigen::Vector3d offset = s.target - start;
        std::string c = "G1";
        Eigen::Vector3d rounded;
        for (int k = 0; k < 3; ++k) {
            rounded[k] = std::round(offset[k] * 1e4) / 1e4;
            const double d = rounded[k] - sentMm[k];
            if (std::abs(d) >= 0.5e-4)
                c += std::string(" ") + "XYZ"[k] + formatNumber(d, 4);
        }
        sentMm = rounded;
        if (s.feedMmPerS > 0)
            c += " F" + formatNumber(s.feedMmPerS * 60, 4);
        out.push_back(std::move(c));
    }
    if (!parser_.relative()) // the program's mode after the arc's line
        out.emplace_back("G90");
    return out;
}

// ---- the check ----------------------------------------------------------------------------------

namespace {

// The pass over the lines: the problems counted (the first maxProblems kept), the fatal ones end it.
class Checker {
public:
    Checker(JobLines& lines, const RobotProfile& profile, const Eigen::Vector3d& startMm, const JobCheckModel& model)
        : lines_(lines), model_(model), parse_(profile, startMm, model, true) {
        if (!parse_.time())
            check_.estimateUnknown =
                model.motionUnknown.empty() ? "the firmware's motion limits are not known" : model.motionUnknown;
    }

    JobCheckResult run(const std::function<bool(std::uint64_t)>& progress) {
        std::string line;
        while (lines_.next(line)) {
            ++lineNo_;
            if (progress && lineNo_ % kCheckProgressLines == 0 && !progress(lineNo_))
                return fatal(lines_.name + ": check cancelled at line " + std::to_string(lineNo_));
            bytes_ += line.size() + 1;
            if (lineNo_ == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) // a UTF-8 byte order mark: no G-code
                line.erase(0, 3);
            if (const int bad = nonTextByte(line); bad >= 0) {
                if (!nonText(line, bad))
                    return fatal(lines_.name + ": not a G-code text file: binary data at line " +
                                 std::to_string(lineNo_) + " (byte 0x" +
                                 hexByte(static_cast<unsigned char>(line[std::size_t(bad)])) + ")");
                continue;
            }
            commandLine(line);
        }
        return finish();
    }

private:
    void problem(const std::string& text, std::string reason) {
        ++check_.problemCount;
        if (check_.problems.size() < model_.maxProblems)
            check_.problems.push_back({lineNo_, shortText(text), std::move(reason)});
    }

    // A line with a non-text byte at `bad`: a problem of its own, or (false) the file is binary.
    bool nonText(const std::string& line, int bad) {
        nonText_ += std::uint64_t(
            std::count_if(line.begin(), line.end(), [](char c) { return !isTextByte(static_cast<unsigned char>(c)); }));
        if (line.find('\0') != std::string::npos || nonText_ * 20 > bytes_)
            return false;
        problem(line, "non-text byte 0x" + hexByte(static_cast<unsigned char>(line[std::size_t(bad)])) + " at column " +
                          std::to_string(bad + 1));
        return true;
    }

    void commandLine(const std::string& line) {
        JobParse::LineCost cost = parse_.line(line, true);
        check_.commands += cost.commands.size();
        if (!cost.commands.empty() || !cost.problem.empty() || cost.event.kind != CamEvent::Kind::None)
            ++commandLines_;
        check_.pathMm += cost.pathMm;
        if (!cost.problem.empty())
            problem(line, cost.problem);
    }

    JobCheckResult fatal(std::string why) {
        check_.fatal = std::move(why);
        check_.sourceLines = lineNo_;
        return std::move(check_);
    }

    JobCheckResult finish() {
        check_.sourceLines = lineNo_;
        if (const std::shared_ptr<JobTime>& time = parse_.time()) {
            time->finish();
            check_.estimatedS = time->totalS();
            check_.estimateKnown = true;
            check_.homings = time->homings();
            check_.time = time;
        }
        if (const std::string e = lines_.error(); !e.empty())
            check_.fatal = e;
        else if (lineNo_ == 0 || commandLines_ == 0)
            check_.fatal = lines_.name + ": no commands in the file";
        check_.cam = parse_.cam().report();
        return std::move(check_);
    }

    JobLines& lines_;
    const JobCheckModel& model_;
    JobParse parse_;
    JobCheckResult check_;
    std::uint64_t lineNo_ = 0, nonText_ = 0, bytes_ = 0, commandLines_ = 0;
};

} // namespace

JobCheckResult checkJob(JobLines& lines, const RobotProfile& profile, const Eigen::Vector3d& startMm,
                        const JobCheckModel& model, const std::function<bool(std::uint64_t)>& progress) {
    return Checker(lines, profile, startMm, model).run(progress);
}

} // namespace delta
