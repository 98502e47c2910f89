// CamLines: a CAM source line into canonical lines, by the table of core/portable/gcode_modal.h.
#include "core/program/cam_lines.h"

#include "core/base/number_format.h"
#include "core/portable/gcode_modal.h"
#include "core/program/command_text.h"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace delta {

namespace cam = portable::cam;

namespace {

bool isBlank(char c) {
    return c == ' ' || c == '\t' || c == '\r';
}
bool isDigit(char c) {
    return c >= '0' && c <= '9';
}
char upper(char c) {
    return (c >= 'a' && c <= 'z') ? static_cast<char>(c - 'a' + 'A') : c;
}

std::string trimmed(std::string_view s) {
    std::size_t b = 0, e = s.size();
    while (b < e && isBlank(s[b]))
        ++b;
    while (e > b && isBlank(s[e - 1]))
        --e;
    return std::string(s.substr(b, e - b));
}

std::string codeName(char letter, int tenths) {
    std::string s(1, letter);
    s += std::to_string(tenths / 10);
    if (tenths % 10)
        s += "." + std::to_string(tenths % 10);
    return s;
}

std::string col(std::uint32_t c) {
    return "column " + std::to_string(c) + ": ";
}

constexpr std::string_view kBom = "\xEF\xBB\xBF";

// The reasons a parameter word is not taken, by letter.
std::string notAWord(char l) {
    if (l == 'A' || l == 'B' || l == 'C' || l == 'U' || l == 'V' || l == 'W')
        return std::string("'") + l + "': the robot moves X Y Z only";
    if (l == 'K')
        return "'K': arcs in the XY plane only (I J or R)";
    if (l == 'E')
        return "'E': no extruder here";
    return std::string("'") + l + "' is not a word here";
}

} // namespace

std::string CamReport::ignoredText() const {
    if (ignored.empty())
        return {};
    std::string s = "ignored: ";
    for (std::size_t i = 0; i < ignored.size(); ++i)
        s += (i ? ", " : "") + std::to_string(ignored[i].second) + "\u00d7 " + ignored[i].first;
    return s;
}

std::string CamReport::mappedText() const {
    if (mapped.empty())
        return {};
    std::string s = "mapped: ";
    for (std::size_t i = 0; i < mapped.size(); ++i)
        s += (i ? ", " : "") + std::to_string(mapped[i].second) + "\u00d7 " + mapped[i].first;
    return s;
}

std::string CamReport::endText() const {
    if (endLine == 0)
        return {};
    std::string s = "program end at line " + std::to_string(endLine);
    if (linesAfterEnd > 0)
        s += "; " + std::to_string(linesAfterEnd) + (linesAfterEnd == 1 ? " line" : " lines") +
             " with commands after it not sent";
    return s;
}

// One line's words: its commands (table codes or one device command) and parameters.
struct CamLines::Parsed {
    struct Command {
        const cam::Code* code = nullptr; // nullptr: a device command
        char letter = 0;
        int tenths = 0;
        std::uint32_t col = 0;
    };
    struct Param {
        bool has = false, valued = false;
        std::string text; // the number as written, without spaces
        double value = 0;
        std::uint32_t col = 0;
    };
    std::vector<Command> commands;
    std::array<Param, 26> params{};
    std::vector<std::uint32_t> paramOrder;                      // letters in the order written
    std::string comment;                                        // the first comment's text
    bool message = false;                                       // M117: `comment` holds its text
    bool delimiter = false;                                     // a '%' line
    bool any = false;                                           // any word at all
    std::string source;                                         // the line (byte order mark removed)
    std::vector<std::pair<std::uint32_t, std::string>> ignored; // this line's words that mean nothing here, by column
    std::vector<std::pair<std::string, std::vector<std::string>>> mapped;

    const Param& p(char l) const { return params[std::size_t(l - 'A')]; }
    bool has(char l) const { return p(l).has; }
    const Command* find(int tenths, char letter = 'G') const {
        for (const Command& c : commands)
            if (c.code && c.letter == letter && c.tenths == tenths)
                return &c;
        return nullptr;
    }
};

CamLines::CamLines(CamOptions options, const Eigen::Vector3d& startMm, const Eigen::Vector3d& homeMm)
    : opt_(std::move(options)), pos_(startMm), home_(homeMm) {}

Eigen::Vector3d CamLines::offsetMm() const {
    Eigen::Vector3d work(0, 0, 0);
    if (const auto& w = opt_.workOffsetsMm[std::size_t(workOffset_)])
        work = *w;
    else if (workOffset_ == 0 && opt_.paperZMm)
        work.z() = *opt_.paperZMm;
    return work + g92_;
}

// ---- scan ---------------------------------------------------------------------------------------

namespace {

// A number at p: [+-] digits [. digits], blanks allowed after the sign; its text without them into `text`.
const char* readNumber(const char* p, const char* end, std::string& text, double& value) {
    text.clear();
    if (p < end && (*p == '+' || *p == '-')) {
        if (*p == '-')
            text += '-';
        ++p;
        while (p < end && isBlank(*p))
            ++p;
    }
    int digits = 0;
    while (p < end && (isDigit(*p) || *p == '.')) {
        if (*p == '.' && text.find('.') != std::string::npos)
            return nullptr;
        digits += isDigit(*p);
        text += *p++;
    }
    if (digits == 0)
        return nullptr;
    const char* b = text.data();
    const auto r = std::from_chars(b, b + text.size(), value, std::chars_format::fixed);
    if (r.ec != std::errc())
        return nullptr;
    return p;
}

unsigned xorBytes(std::string_view s) {
    unsigned x = 0;
    for (char c : s)
        x ^= static_cast<unsigned char>(c);
    return x;
}

} // namespace

namespace {

// One word as read: its letter, its number as written (without blanks) and its columns.
struct Word {
    char letter;
    std::string text;
    double value;
    bool valued;
    std::uint32_t col, numberCol;
};

// A G or M word into the line's commands (M117 marks the line a message); false with the problem.
bool storeCommand(CamLines::Parsed& out, const Word& w, std::string& problem) {
    const double tenths = w.value * 10;
    const long code = std::lround(tenths);
    if (!w.valued) {
        problem = col(w.col) + "'" + std::string(1, w.letter) + "' needs a number";
        return false;
    }
    if (w.value < 0 || w.value > 9999 || std::abs(tenths - double(code)) > 1e-6) {
        problem = col(w.numberCol) + "malformed command number";
        return false;
    }
    CamLines::Parsed::Command c;
    c.letter = w.letter;
    c.tenths = int(code);
    c.code = cam::findCode(w.letter, c.tenths);
    c.col = w.col;
    out.commands.push_back(c);
    out.message = out.message || (w.letter == 'M' && c.tenths == 1170);
    return true;
}

// A parameter word, or the leading line number (`first`: stripped, a checksum may follow); false with the problem.
bool storeParameter(CamLines::Parsed& out, const Word& w, bool first, std::string& problem) {
    if (w.letter == 'N' && first) {
        if (!w.valued || w.value < 0 || w.value != std::floor(w.value)) {
            problem = col(w.valued ? w.numberCol : w.col) + "line number N must be a whole number";
            return false;
        }
        out.params['N' - 'A'].col = w.col;
        return true;
    }
    CamLines::Parsed::Param& q = out.params[std::size_t(w.letter - 'A')];
    if (q.has) {
        problem = col(w.col) + "'" + std::string(1, w.letter) + "' appears twice";
        return false;
    }
    q.has = true;
    q.valued = w.valued;
    q.text = w.text;
    q.value = w.value;
    q.col = w.col;
    out.paramOrder.push_back(std::uint32_t(w.letter - 'A'));
    return true;
}

// "*<sum>" at star: Marlin's checksum, the XOR of every byte before it, after a line number; only a ';' comment may
// follow. Returns the byte after it, nullptr after a problem.
const char* checksum(const char* begin, const char* star, const char* end, const CamLines::Parsed& out,
                     std::string& problem) {
    auto at = [begin](const char* q) { return static_cast<std::uint32_t>(q - begin + 1); };
    std::string t;
    double sum = 0;
    const char* p = readNumber(star + 1, end, t, sum);
    if (!p || t.find_first_of("-.") != std::string::npos || sum > 255) {
        problem = col(at(star + 1)) + "checksum after '*' must be a whole number 0..255";
        return nullptr;
    }
    if (!out.params['N' - 'A'].col) {
        problem = col(at(star)) + "checksum without a line number (N)";
        return nullptr;
    }
    if (const unsigned x = xorBytes(std::string_view(begin, std::size_t(star - begin))); x != unsigned(sum)) {
        problem = col(at(star)) + "checksum mismatch: the line says *" + std::to_string(unsigned(sum)) +
                  ", its bytes give *" + std::to_string(x);
        return nullptr;
    }
    while (p < end && isBlank(*p))
        ++p;
    if (p < end && *p != ';') {
        problem = col(at(p)) + "text after the checksum";
        return nullptr;
    }
    return p;
}

} // namespace

bool CamLines::scan(std::string_view text, Parsed& out, std::string& problem) const {
    const char* const begin = text.data();
    const char* const end = begin + text.size();
    const char* p = begin;
    auto at = [begin](const char* q) { return static_cast<std::uint32_t>(q - begin + 1); };
    while (p < end && isBlank(*p))
        ++p;
    out.delimiter = p < end && *p == '%';
    if (out.delimiter)
        return true;
    bool first = true;
    while (p < end) {
        const char ch = *p;
        if (isBlank(ch)) {
            ++p;
            continue;
        }
        if (ch == ';') {
            if (out.comment.empty())
                out.comment = trimmed(std::string_view(p + 1, std::size_t(end - p - 1)));
            break;
        }
        if (ch == '(') {
            const char* close = std::find(p, end, ')');
            if (close == end) {
                problem = col(at(p)) + "comment '(' is not closed";
                return false;
            }
            if (out.comment.empty())
                out.comment = trimmed(std::string_view(p + 1, std::size_t(close - p - 1)));
            p = close + 1;
            continue;
        }
        if (ch == '*') {
            if (!(p = checksum(begin, p, end, out, problem)))
                return false;
            continue;
        }
        const char l = upper(ch);
        if (l < 'A' || l > 'Z') {
            const bool printable = static_cast<unsigned char>(ch) >= 0x20 && static_cast<unsigned char>(ch) < 0x7f;
            problem =
                col(at(p)) + (printable ? "unexpected character '" + std::string(1, ch) + "'" : "unexpected byte");
            return false;
        }
        const char* wordAt = p++;
        while (p < end && isBlank(*p))
            ++p;
        const char* numberAt = p;
        std::string num;
        double value = 0;
        bool valued = false;
        if (p < end && (isDigit(*p) || *p == '.' || *p == '-' || *p == '+')) {
            const char* after = readNumber(p, end, num, value);
            if (!after || (after < end &&
                           (isDigit(*after) || *after == '.' || *after == '-' || *after == '+' || *after == ','))) {
                problem = col(at(numberAt)) + "malformed number";
                return false;
            }
            p = after;
            valued = true;
        }
        out.any = true;
        if (l == 'G' || l == 'M') {
            if (!storeCommand(out, Word{l, num, value, valued, at(wordAt), at(numberAt)}, problem))
                return false;
            if (out.message) { // M117 <text>: the rest of the line up to ';' or a checksum
                const char* stop = p;
                while (stop < end && *stop != ';' && *stop != '*')
                    ++stop;
                out.comment = trimmed(std::string_view(p, std::size_t(stop - p)));
                p = stop;
            }
        } else if (!storeParameter(out, Word{l, num, value, valued, at(wordAt), at(numberAt)}, first, problem)) {
            return false;
        }
        first = false;
    }
    return true;
}

// ---- execute ------------------------------------------------------------------------------------

CamLine CamLines::line(std::string_view source, std::uint64_t lineNo) {
    CamLine out;
    Parsed p;
    if (lineNo == 1 && source.substr(0, kBom.size()) == kBom)
        source.remove_prefix(kBom.size());
    p.source = std::string(source);
    if (ended_) {
        out.afterEnd = !jobCommand(source).empty() && trimmed(source).rfind('%', 0) != 0;
        report_.linesAfterEnd += out.afterEnd;
        return out;
    }
    if (!scan(p.source, p, out.problem))
        return out;
    if (p.delimiter || (!p.any))
        return out;
    // The modal state as it was: a refused line changes nothing.
    const Eigen::Vector3d pos = pos_, g92 = g92_;
    const int workOffset = workOffset_, motion = motion_;
    const bool relative = relative_, spindleOn = spindleOn_, penDown = penDown_, ended = ended_;
    const std::string feed = feed_, feedSent = feedSent_;
    const double spindleS = spindleS_;
    execute(p, out);
    if (!out.problem.empty()) {
        pos_ = pos;
        g92_ = g92;
        workOffset_ = workOffset;
        motion_ = motion;
        relative_ = relative;
        spindleOn_ = spindleOn;
        penDown_ = penDown;
        ended_ = ended;
        feed_ = feed;
        feedSent_ = feedSent;
        spindleS_ = spindleS;
        out.commands.clear();
        out.event = CamEvent();
        return out;
    }
    std::stable_sort(p.ignored.begin(), p.ignored.end()); // as written
    for (std::size_t i = 0; i < p.ignored.size(); ++i)
        out.ignored += (i ? " " : "") + p.ignored[i].second;
    if (!out.ignored.empty())
        addIgnored(out.ignored);
    for (const auto& [from, to] : p.mapped)
        addMapped(from, to);
    switch (out.event.kind) {
    case CamEvent::Kind::End:
        report_.endLine = lineNo;
        break;
    case CamEvent::Kind::Pause:
        // The streamer holds the robot once this M400's ok came (every move before the pause done): a command
        // of the job like any other, so the check's count, the wire and the firmware's line count agree.
        out.commands.emplace_back("M400");
        ++report_.pauses;
        break;
    case CamEvent::Kind::Message:
        ++report_.messages;
        break;
    case CamEvent::Kind::None:
        break;
    }
    return out;
}

void CamLines::addIgnored(const std::string& key) {
    for (auto& [k, n] : report_.ignored)
        if (k == key) {
            ++n;
            return;
        }
    report_.ignored.emplace_back(key, 1);
}

void CamLines::addMapped(const std::string& from, const std::vector<std::string>& to) {
    std::string key = from + " \u2192 ";
    for (std::size_t i = 0; i < to.size(); ++i)
        key += (i ? "; " : "") + to[i];
    if (to.empty())
        key += "(nothing yet)";
    for (auto& [k, n] : report_.mapped)
        if (k == key) {
            ++n;
            return;
        }
    report_.mapped.emplace_back(key, 1);
}

// A device command (not in the table) goes as written, alone on its line (the firmware's rules judge it); M117 is a
// message, alone too. True when the line was one of them (done or refused).
bool CamLines::alone(const Parsed& p, CamLine& out) const {
    for (const Parsed::Command& c : p.commands)
        if (!c.code && !(c.letter == 'M' && c.tenths == 1170)) {
            if (p.commands.size() > 1) {
                const Parsed::Command& other = &c == &p.commands.front() ? p.commands[1] : p.commands.front();
                out.problem = col(c.col) + codeName(c.letter, c.tenths) +
                              " is a device command: alone on its line, not with " +
                              codeName(other.letter, other.tenths);
                return true;
            }
            out.commands.push_back(jobCommand(p.source));
            return true;
        }
    if (!p.message)
        return false;
    if (p.commands.size() > 1) {
        out.problem = col(p.commands.back().col) + "M117 (a message) must be alone on its line";
        return true;
    }
    out.event.kind = CamEvent::Kind::Message;
    out.event.code = "M117";
    out.event.text = p.comment;
    return true;
}

// Two codes of one modal group, or a refused code (empty: none).
std::string CamLines::codeProblem(const Parsed& p) const {
    for (std::size_t i = 0; i < p.commands.size(); ++i) {
        const Parsed::Command& c = p.commands[i];
        for (std::size_t j = 0; j < i; ++j) {
            const Parsed::Command& d = p.commands[j];
            if (c.code->group == d.code->group && !cam::mayShareLine(*c.code, *d.code) &&
                !(c.code->group == cam::Group::NonModal && (c.tenths == 40 || d.tenths == 40)))
                return col(c.col) + codeName(d.letter, d.tenths) + " and " + codeName(c.letter, c.tenths) +
                       " are of one modal group: one of them a line";
        }
        if (c.code->handling == cam::Handling::Refused)
            return c.letter == 'G' && c.tenths == 200
                       ? std::string(cam::kInchesRefused)
                       : col(c.col) + codeName(c.letter, c.tenths) + ": " + c.code->meaning;
    }
    return {};
}

// A parameter no command of the line takes (F, S, T are modal; coordinates continue the modal motion), or one
// without its number (empty: none).
std::string CamLines::paramProblem(const Parsed& p) const {
    const bool g4 = p.find(40), g64 = p.find(640), m110 = p.find(1100, 'M');
    const bool arcMotion = p.find(20) || p.find(30) || (!p.find(0) && !p.find(10) && (motion_ == 2 || motion_ == 3));
    for (std::uint32_t i : p.paramOrder) {
        const char l = char('A' + i);
        const Parsed::Param& q = p.params[i];
        const bool arcWord = l == 'I' || l == 'J' || l == 'R';
        bool ok = l == 'X' || l == 'Y' || l == 'Z' || l == 'F' || l == 'S' || l == 'T';
        ok = ok || (arcWord && arcMotion) || (l == 'P' && (g4 || g64)) || (l == 'Q' && g64) || (l == 'N' && m110);
        if (!ok)
            return col(q.col) + (arcWord ? std::string("'") + l + "' belongs to an arc (G2/G3), not to this line"
                                 : (l == 'P' || l == 'Q') ? std::string("'") + l + "' without G4 or G64"
                                                          : notAWord(l));
        if (!q.valued && l != 'X' && l != 'Y' && l != 'Z')
            return col(q.col) + "'" + std::string(1, l) + "' needs a number";
    }
    return {};
}

// G92: the current position reads as the given coordinates (the G92 offset changes; the work offset stays).
void CamLines::setPosition(const Parsed& p, std::uint32_t column, CamLine& out) {
    if (!p.has('X') && !p.has('Y') && !p.has('Z')) {
        out.problem = col(column) + "G92 needs at least one of X, Y, Z";
        return;
    }
    const Eigen::Vector3d work = offsetMm() - g92_;
    for (int k = 0; k < 3; ++k) {
        const Parsed::Param& q = p.p(char('X' + k));
        if (!q.has)
            continue;
        if (!q.valued) {
            out.problem = col(q.col) + "'" + std::string(1, char('X' + k)) + "' needs a number";
            return;
        }
        g92_[k] = pos_[k] - q.value - work[k];
    }
}

// The words `letters` of the line as written after `code`: "G4 P100", "G28 X".
std::string CamLines::withWords(const Parsed& p, std::string code, const char* letters) {
    for (const char* l = letters; *l; ++l)
        if (p.has(*l))
            code += std::string(" ") + *l + p.p(*l).text;
    return code;
}

// One code of the line that is neither ignored, spindle nor motion, in the order of execution.
void CamLines::runCode(const Parsed& p, std::size_t command, CamLine& out, bool& machine) {
    const Parsed::Command& c = p.commands[command];
    const std::string name = codeName(c.letter, c.tenths);
    const int n = c.tenths / 10 - 54;
    switch (c.letter == 'M' ? -c.tenths - 1 : c.tenths) {
    case 40: // G4: P or S as written
        out.commands.push_back(withWords(p, "G4", "PS"));
        return;
    case 210:
    case 900:
    case 910:
        relative_ = c.tenths == 910 ? true : c.tenths == 900 ? false : relative_;
        out.commands.push_back(name);
        return;
    case 540:
    case 550:
    case 560:
    case 570:
    case 580:
    case 590:
        if (n > 0 && !opt_.workOffsetsMm[std::size_t(n)])
            out.problem = col(c.col) + name + ": work offset " + std::to_string(n + 1) +
                          " is not set for this job (G54 is the paper height)";
        else
            workOffset_ = n;
        return;
    case 280: // G28: home, the axis words as written; the G92 offset is cleared
        out.commands.push_back(withWords(p, "G28", "XYZ"));
        pos_ = home_;
        g92_.setZero();
        return;
    case 920:
        return setPosition(p, c.col, out);
    case 921:
        g92_.setZero();
        return;
    case 530:
        machine = true;
        return;
    case -1:                                                  // M0
    case -11:                                                 // M1
        out.event = {CamEvent::Kind::Pause, p.comment, name}; // its M400: line(), after the line's commands
        return;
    case -21:  // M2
    case -301: // M30
        out.event = {CamEvent::Kind::End, {}, name};
        ended_ = true;
        return;
    default:
        out.problem = col(c.col) + name + ": not handled here";
        return;
    }
}

void CamLines::execute(Parsed& p, CamLine& out) {
    if (alone(p, out))
        return;
    out.problem = codeProblem(p);
    if (out.problem.empty())
        out.problem = paramProblem(p);
    if (!out.problem.empty())
        return;
    std::stable_sort(p.commands.begin(), p.commands.end(),
                     [](const Parsed::Command& a, const Parsed::Command& b) { return a.code->order < b.code->order; });
    if (p.has('F')) {
        if (!(p.p('F').value > 0)) {
            out.problem = col(p.p('F').col) + "feed rate F must be positive";
            return;
        }
        feed_ = p.p('F').text;
    }
    if (p.has('T'))
        p.ignored.emplace_back(p.p('T').col, "T" + p.p('T').text);
    spindle(p, out);
    bool machine = false;
    for (std::size_t i = 0; i < p.commands.size() && out.problem.empty(); ++i) {
        const Parsed::Command& c = p.commands[i];
        if (c.code->handling == cam::Handling::Ignored)
            p.ignored.emplace_back(c.col, codeName(c.letter, c.tenths));
        else if (c.code->group != cam::Group::Spindle && c.code->group != cam::Group::Motion) // spindle(), motion()
            runCode(p, i, out, machine);
    }
    if (!out.problem.empty())
        return;
    if (p.find(280) || p.find(920)) { // they take the axis words
        for (int m : {0, 10, 20, 30})
            if (const Parsed::Command* mc = p.find(m)) {
                out.problem = col(mc->col) + codeName('G', m) + " and " + (p.find(280) ? "G28" : "G92") +
                              " both take the axis words: one of them a line";
                return;
            }
        return;
    }
    // The stop (M0/M1/M2/M30) runs after the motion: keep the event, move first.
    const CamEvent event = out.event;
    motion(p, out, machine);
    if (out.problem.empty())
        out.event = event;
}

// M3/M4/M5 and S by the job's tool mapping.
void CamLines::spindle(Parsed& p, CamLine& out) {
    const Parsed::Command* on = p.find(30, 'M') ? p.find(30, 'M') : p.find(40, 'M');
    const Parsed::Command* off = p.find(50, 'M');
    const bool s = p.has('S') && !p.find(40); // G4's S is the dwell
    const Parsed::Param& sw = p.p('S');
    const ToolMapping& t = opt_.tool;
    std::string from;
    if (on)
        from = codeName('M', on->tenths);
    if (s)
        from += (from.empty() ? "S" : " S") + sw.text;
    if (off)
        from += (from.empty() ? "M5" : " M5");
    if (from.empty())
        return;
    if (s)
        spindleS_ = sw.value;
    const std::uint32_t at = std::min(on ? on->col : ~0u, std::min(s ? sw.col : ~0u, off ? off->col : ~0u));
    if (t.preset == ToolMapping::Preset::None) {
        p.ignored.emplace_back(at, from);
        return;
    }
    std::vector<std::string> cmds;
    switch (t.preset) {
    case ToolMapping::Preset::None:
        break;
    case ToolMapping::Preset::ServoPen:
        if (on || (s && spindleOn_ && !off)) {
            const double angle = s ? sw.value : spindleS_ >= 0 ? spindleS_ : t.downDeg;
            if (!(angle >= 0 && angle <= 180)) {
                out.problem = col(s ? sw.col : on->col) + "S" + formatNumber(angle) +
                              ": servo-pen takes M3 S as the servo angle, 0..180 degrees";
                return;
            }
            cmds.push_back("M280 P0 S" + (s ? sw.text : formatNumber(angle)));
            spindleOn_ = penDown_ = true;
        }
        if (off) {
            cmds = pen(false);
            spindleOn_ = false;
        }
        break;
    case ToolMapping::Preset::SpindlePen:
        if (on || off) {
            cmds = pen(on != nullptr);
            spindleOn_ = on != nullptr;
        } else {
            p.ignored.emplace_back(at, from); // a speed alone: nothing for a pen
            return;
        }
        break;
    case ToolMapping::Preset::LaserPen: // the moves decide (motion()); M5 lifts now
        if (on || off)
            spindleOn_ = on != nullptr;
        if (off && penDown_)
            cmds = pen(false);
        break;
    }
    out.commands.insert(out.commands.end(), cmds.begin(), cmds.end());
    if (!cmds.empty() || t.preset != ToolMapping::Preset::LaserPen) // the laser's S: its moves are the mapping
        p.mapped.emplace_back(from, cmds);
}

// The pen down or up by the mapping: a servo angle, or a Z height in the work coordinates.
std::vector<std::string> CamLines::pen(bool down) {
    penDown_ = down;
    const ToolMapping& t = opt_.tool;
    if (t.pen == ToolMapping::Pen::Servo)
        return {"M280 P0 S" + formatNumber(down ? t.downDeg : t.upDeg)};
    const double z = (down ? t.downZMm : t.upZMm) + offsetMm().z();
    std::vector<std::string> out;
    if (relative_)
        out.emplace_back("G90");
    if (down) {
        out.push_back("G1 Z" + formatNumber(z, 4) + " F" + formatNumber(t.plungeMmPerMin));
        feedSent_ = "plunge"; // the file's F goes again on its next feed move
    } else {
        out.push_back("G0 Z" + formatNumber(z, 4));
    }
    if (relative_)
        out.emplace_back("G91");
    pos_.z() = z;
    return out;
}

// X Y Z of a move in robot coordinates: absolute ones with the offsets added (as written when there are none),
// relative ones as written. The tracked position follows.
std::string CamLines::axisText(const Parsed& p, bool machine) {
    const Eigen::Vector3d off = machine ? Eigen::Vector3d(0, 0, 0) : offsetMm();
    std::string s;
    for (int k = 0; k < 3; ++k) {
        const char l = char('X' + k);
        const Parsed::Param& q = p.p(l);
        if (!q.has)
            continue;
        s += ' ';
        s += l;
        if (relative_) {
            s += q.text;
            pos_[k] += q.value;
            continue;
        }
        const double v = q.value + off[k];
        s += off[k] == 0 ? q.text : formatNumber(v, 4);
        pos_[k] = v;
    }
    return s;
}

// The line's motion (given, or the modal one for coordinates alone) as one canonical G0..G3 line.
void CamLines::motion(Parsed& p, CamLine& out, bool machine) {
    int mot = -1;
    for (const Parsed::Command& c : p.commands)
        if (c.code->group == cam::Group::Motion && c.code->handling != cam::Handling::Ignored)
            mot = c.tenths / 10;
    const bool axes = p.has('X') || p.has('Y') || p.has('Z');
    const bool arcWords = p.has('I') || p.has('J') || p.has('R');
    if (mot < 0 && (axes || arcWords)) {
        if (motion_ < 0) {
            std::uint32_t first = 0;
            for (char l : {'X', 'Y', 'Z', 'I', 'J', 'R'})
                if (p.has(l) && (first == 0 || p.p(l).col < first))
                    first = p.p(l).col;
            out.problem = col(first) + "coordinates without a motion command (G0, G1, G2 or G3)";
            return;
        }
        mot = motion_;
    }
    if (mot < 0)
        return;
    motion_ = mot;
    if (!axes && !(mot >= 2 && arcWords))
        return; // the modal motion only
    for (char l : {'X', 'Y', 'Z'})
        if (p.has(l) && !p.p(l).valued) {
            out.problem = col(p.p(l).col) + "'" + std::string(1, l) + "' needs a number";
            return;
        }
    if (opt_.tool.preset == ToolMapping::Preset::LaserPen) {
        const bool draw = mot >= 1 && spindleOn_ && spindleS_ != 0;
        if (draw != penDown_) {
            const std::vector<std::string> c = pen(draw);
            out.commands.insert(out.commands.end(), c.begin(), c.end());
            p.mapped.emplace_back(draw ? "G1/G2/G3 with the laser on" : mot == 0 ? "G0 (travel)" : "G1 with S0", c);
        }
    }
    std::string g = "G" + std::to_string(mot) + axisText(p, machine);
    if (mot >= 2)
        for (char l : {'I', 'J', 'R'})
            if (p.has(l))
                g += std::string(" ") + l + p.p(l).text;
    // F where the file wrote it (G0 included: the firmware and the parser keep it as the feed); an F of an earlier
    // line on the first feed move after it that the firmware has not had.
    if (p.has('F') || (mot >= 1 && !feed_.empty() && feed_ != feedSent_)) {
        g += " F" + feed_;
        feedSent_ = feed_;
    }
    out.commands.push_back(std::move(g));
}

} // namespace delta
