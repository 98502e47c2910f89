// Streaming G-code parser: one pass over each line into a word block, then the block's command runs on the modal state.
#include "core/program/gcode_parser.h"

#include "core/base/number_format.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <istream>
#include <numbers>
#include <sstream>

namespace delta {

namespace {

constexpr std::uint32_t bit(char letter) { return 1u << (letter - 'A'); }
constexpr std::uint32_t kAxes = bit('X') | bit('Y') | bit('Z');
constexpr std::uint32_t kParams =
    kAxes | bit('F') | bit('I') | bit('J') | bit('R') | bit('P') | bit('S') | bit('N');

// Command codes: G and M numbers times ten (G38.2 → 382), M offset so that they never meet G.
constexpr int kM = 100000;
constexpr int g(int n) { return n * 10; }
constexpr int m(int n) { return kM + n * 10; }

std::string commandName(int code) {
    const bool isM = code >= kM;
    const int v = isM ? code - kM : code;
    std::string s(1, isM ? 'M' : 'G');
    s += std::to_string(v / 10);
    if (v % 10)
        s += "." + std::to_string(v % 10);
    return s;
}

bool isSetting(int code) {
    return code == g(17) || code == g(20) || code == g(21) || code == g(90) || code == g(91) || code == g(94);
}

constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                             1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

// A decimal number without exponent: [+-] digits [. digits] or [+-] . digits.
// With at most 15 significant digits the mantissa and the power of ten are exact doubles, so one
// division gives the correctly rounded value (the same as std::from_chars); longer numbers go
// through std::from_chars. Returns the end of the number, or nullptr when there are no digits.
inline const char* parseNumber(const char* p, const char* end, double& out) {
    bool negative = false;
    if (p < end && (*p == '-' || *p == '+')) {
        negative = *p == '-';
        ++p;
    }
    const char* digitsBegin = p;
    std::uint64_t mantissa = 0;
    int digits = 0, fraction = 0;
    while (p < end && static_cast<unsigned char>(*p - '0') < 10) {
        mantissa = mantissa * 10 + static_cast<unsigned>(*p - '0');
        ++digits;
        ++p;
    }
    if (p < end && *p == '.') {
        ++p;
        while (p < end && static_cast<unsigned char>(*p - '0') < 10) {
            mantissa = mantissa * 10 + static_cast<unsigned>(*p - '0');
            ++digits;
            ++fraction;
            ++p;
        }
    }
    if (digits == 0)
        return nullptr;
    double v;
    if (digits <= 15) {
        v = fraction ? static_cast<double>(mantissa) / kPow10[fraction] : static_cast<double>(mantissa);
    } else {
        const auto res = std::from_chars(digitsBegin, p, v, std::chars_format::fixed);
        if (res.ec != std::errc() || res.ptr != p)
            return nullptr;
    }
    out = negative ? -v : v;
    return p;
}

// XOR of the bytes in [b, e): eight at a time, then folded to one byte.
inline unsigned xorBytes(const char* b, const char* e) {
    std::uint64_t wide = 0;
    for (; e - b >= 8; b += 8) {
        std::uint64_t w;
        std::memcpy(&w, b, 8);
        wide ^= w;
    }
    unsigned x = 0;
    for (; b < e; ++b)
        x ^= static_cast<unsigned char>(*b);
    for (int i = 0; i < 8; ++i)
        x ^= static_cast<unsigned>((wide >> (8 * i)) & 0xff);
    return x;
}

inline bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::string_view trim(const char* b, const char* e) {
    while (b < e && isSpace(*b))
        ++b;
    while (e > b && isSpace(e[-1]))
        --e;
    return {b, static_cast<std::size_t>(e - b)};
}

} // namespace

struct GcodeParser::Block {
    std::uint32_t seen = 0;    // parameter letters present
    std::uint32_t valued = 0;  // ... and those that had a number
    double value[26];
    std::uint32_t col[26];
    int action = -1;  // the one command of the line (code as above), −1 if none
    std::uint32_t actionCol = 0;
    std::array<int, 6> settings{};
    int settingCount = 0;
    bool hasN = false;
    long n = 0;
    std::array<std::string_view, 8> comments{};
    int commentCount = 0;

    bool has(char l) const { return seen & bit(l); }
    double v(char l) const { return value[l - 'A']; }
    std::uint32_t c(char l) const { return col[l - 'A']; }
};

std::string GcodeError::toString(std::string_view source) const {
    std::string s;
    if (!source.empty()) {
        s += source;
        s += ": ";
    }
    s += "line " + std::to_string(line) + ", column " + std::to_string(column) + ": '" + lineText + "': " + reason;
    return s;
}

std::string GcodeParse::errorText(std::string_view source) const {
    std::string s;
    for (const GcodeError& e : errors)
        s += e.toString(source) + "\n";
    if (errorCount > errors.size())
        s += std::to_string(errorCount - errors.size()) + " more errors\n";
    return s;
}

GcodeParser::GcodeParser(GcodeOptions options) : opt_(std::move(options)), pos_(opt_.startMm) {
    program_.startMm = opt_.startMm;
    program_.homeMm = opt_.homeMm;
}

Program GcodeParser::drain() {
    Program out;
    drainInto(out);
    return out;
}

void GcodeParser::drainInto(Program& out) {
    out.steps.clear();
    out.texts.clear();
    out.startMm = program_.startMm;
    out.homeMm = program_.homeMm;
    std::swap(out.steps, program_.steps);
    std::swap(out.texts, program_.texts);
    program_.startMm = pos_;
}

void GcodeParser::error(const char* begin, const char* end, std::uint32_t column, std::string reason) {
    ++errorCount_;
    if (errors_.size() >= opt_.maxErrors)
        return;
    GcodeError e;
    e.line = lineNo_;
    e.column = column;
    const std::size_t len = static_cast<std::size_t>(end - begin);
    e.lineText.assign(begin, len > 80 ? 80 : len);
    if (len > 80)
        e.lineText += "...";
    e.reason = std::move(reason);
    errors_.push_back(std::move(e));
}

void GcodeParser::feed(std::string_view chunk) {
    const char* p = chunk.data();
    const char* const end = p + chunk.size();
    if (!carry_.empty() || carryTooLong_) {
        const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
        const char* stop = nl ? nl : end;
        if (!carryTooLong_) {
            const std::size_t room = opt_.maxLineLength + 1 - carry_.size();
            const std::size_t take = std::min(room, static_cast<std::size_t>(stop - p));
            carry_.append(p, take);
            if (carry_.size() > opt_.maxLineLength)
                carryTooLong_ = true;
        }
        if (!nl)
            return;
        parseLine(carry_.data(), carry_.data() + carry_.size());
        carry_.clear();
        carryTooLong_ = false;
        p = nl + 1;
    }
    while (p < end) {
        const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
        if (!nl) {
            const std::size_t take = std::min(opt_.maxLineLength + 1, static_cast<std::size_t>(end - p));
            carry_.assign(p, take);
            carryTooLong_ = carry_.size() > opt_.maxLineLength;
            return;
        }
        parseLine(p, nl);
        p = nl + 1;
    }
}

void GcodeParser::finish() {
    if (!carry_.empty() || carryTooLong_)
        parseLine(carry_.data(), carry_.data() + carry_.size());
    carry_.clear();
    carryTooLong_ = false;
}

void GcodeParser::parseLine(const char* begin, const char* end) {
    ++lineNo_;
    if (ended_)
        return;
    if (static_cast<std::size_t>(end - begin) > opt_.maxLineLength) {
        error(begin, end, static_cast<std::uint32_t>(opt_.maxLineLength + 1),
              "line is longer than " + std::to_string(opt_.maxLineLength) + " characters");
        return;
    }
    if (end > begin && end[-1] == '\r')
        --end;
    Block b;
    if (scan(begin, end, b))
        execute(begin, end, b);
}

// Splits the line into words, comments, line number and checksum; false after reporting an error.
bool GcodeParser::scan(const char* begin, const char* end, Block& b) {
    const char* p = begin;
    bool anyWord = false;
    auto colOf = [begin](const char* q) { return static_cast<std::uint32_t>(q - begin + 1); };
    while (p < end) {
        const char ch = *p;
        if (isSpace(ch)) {
            ++p;
            continue;
        }
        if (ch == ';') {
            if (b.commentCount < static_cast<int>(b.comments.size()))
                b.comments[b.commentCount++] = trim(p + 1, end);
            break;
        }
        if (ch == '(') {
            const char* close = static_cast<const char*>(std::memchr(p, ')', static_cast<std::size_t>(end - p)));
            if (!close) {
                error(begin, end, colOf(p), "comment '(' is not closed");
                return false;
            }
            if (b.commentCount < static_cast<int>(b.comments.size()))
                b.comments[b.commentCount++] = trim(p + 1, close);
            p = close + 1;
            continue;
        }
        if (ch == '*') {
            const char* star = p;
            ++p;
            double sum = 0;
            const char* after = parseNumber(p, end, sum);
            if (!after || *p == '-' || *p == '+' || std::memchr(p, '.', static_cast<std::size_t>(after - p)) ||
                sum > 255) {
                error(begin, end, colOf(p), "checksum after '*' must be a whole number 0..255");
                return false;
            }
            p = after;
            while (p < end && isSpace(*p))
                ++p;
            if (p < end && *p != ';') {
                error(begin, end, colOf(p), "text after the checksum");
                return false;
            }
            if (p < end && b.commentCount < static_cast<int>(b.comments.size()))
                b.comments[b.commentCount++] = trim(p + 1, end);
            if (!b.hasN) {
                error(begin, end, colOf(star), "checksum without a line number (N)");
                return false;
            }
            // Marlin's checksum: XOR of every byte before the '*'.
            const unsigned x = xorBytes(begin, star);
            if (x != static_cast<unsigned>(sum)) {
                error(begin, end, colOf(star),
                      "checksum mismatch: the line says *" + std::to_string(static_cast<unsigned>(sum)) +
                          ", its bytes give *" + std::to_string(x));
                return false;
            }
            break;
        }
        const char letter = static_cast<char>(ch & ~0x20);
        if (letter < 'A' || letter > 'Z') {
            if (static_cast<unsigned char>(ch) >= 0x20 && static_cast<unsigned char>(ch) < 0x7f)
                error(begin, end, colOf(p), std::string("unexpected character '") + ch + "'");
            else
                error(begin, end, colOf(p),
                      "unexpected byte 0x" + std::string(1, "0123456789abcdef"[(ch >> 4) & 15]) +
                          std::string(1, "0123456789abcdef"[ch & 15]));
            return false;
        }
        const std::uint32_t wordCol = colOf(p);
        ++p;
        while (p < end && isSpace(*p))
            ++p;
        double value = 0;
        bool hasValue = false;
        const std::uint32_t numberCol = colOf(p);
        if (p < end && (static_cast<unsigned char>(*p - '0') < 10 || *p == '.' || *p == '-' || *p == '+')) {
            const char* after = parseNumber(p, end, value);
            if (!after || (after < end && (static_cast<unsigned char>(*after - '0') < 10 || *after == '.' ||
                                            *after == '-' || *after == '+' || *after == ','))) {
                error(begin, end, numberCol, "malformed number");
                return false;
            }
            p = after;
            hasValue = true;
        }
        if (letter == 'G' || letter == 'M') {
            if (!hasValue) {
                error(begin, end, wordCol, std::string("'") + letter + "' needs a number");
                return false;
            }
            const double tenths = value * 10;
            const long code = std::lround(tenths);
            if (value < 0 || value > 9999 || std::abs(tenths - static_cast<double>(code)) > 1e-6) {
                error(begin, end, numberCol, "malformed command number");
                return false;
            }
            const int full = (letter == 'M' ? kM : 0) + static_cast<int>(code);
            if (isSetting(full)) {
                if (b.settingCount < static_cast<int>(b.settings.size()))
                    b.settings[b.settingCount++] = full;
            } else if (b.action >= 0) {
                error(begin, end, wordCol,
                      "two commands on one line: '" + commandName(b.action) + "' and '" + commandName(full) + "'");
                return false;
            } else {
                b.action = full;
                b.actionCol = wordCol;
            }
            anyWord = true;
            continue;
        }
        if (letter == 'N' && !anyWord) {
            if (!hasValue || value < 0 || value != std::floor(value) || value > 2147483647.0) {
                error(begin, end, hasValue ? numberCol : wordCol, "line number N must be a whole number");
                return false;
            }
            b.hasN = true;
            b.n = static_cast<long>(value);
            anyWord = true;
            continue;
        }
        if (letter == 'N' && b.action != m(110)) {
            error(begin, end, wordCol, "line number N must be the first word");
            return false;
        }
        if (!(kParams & bit(letter))) {
            error(begin, end, wordCol, std::string("unsupported word '") + letter + "'");
            return false;
        }
        if (b.seen & bit(letter)) {
            error(begin, end, wordCol, std::string("'") + letter + "' appears twice");
            return false;
        }
        b.seen |= bit(letter);
        if (hasValue)
            b.valued |= bit(letter);
        b.value[letter - 'A'] = value;
        b.col[letter - 'A'] = wordCol;
        anyWord = true;
    }
    return true;
}

void GcodeParser::execute(const char* begin, const char* end, Block& b) {
    // Check line numbering first: a line out of sequence does nothing.
    if (b.hasN && opt_.checkLineNumbers) {
        if (nextLineNumber_ >= 0 && b.n != nextLineNumber_ && b.action != m(110)) {
            error(begin, end, 1,
                  "line number N" + std::to_string(b.n) + " out of sequence: expected N" +
                      std::to_string(nextLineNumber_));
            return;
        }
        nextLineNumber_ = b.n + 1;
    }

    double unit = unitMm_;
    bool relative = relative_;
    for (int i = 0; i < b.settingCount; ++i) {
        switch (b.settings[i]) {
        case g(20): unit = 25.4; break;
        case g(21): unit = 1.0; break;
        case g(90): relative = false; break;
        case g(91): relative = true; break;
        default: break;  // G17 (XY plane) and G94 (feed per minute) are how this parser works anyway
        }
    }

    int action = b.action;
    std::uint32_t actionCol = b.actionCol;
    if (action < 0 && (b.seen & (kAxes | bit('I') | bit('J') | bit('R')))) {
        if (motion_ < 0) {
            std::uint32_t col = 0;
            for (char l : {'X', 'Y', 'Z', 'I', 'J', 'R'})
                if (b.has(l) && (col == 0 || b.c(l) < col))
                    col = b.c(l);
            error(begin, end, col, "coordinates without a motion command (G0, G1, G2 or G3)");
            return;
        }
        action = motion_;
        actionCol = 1;
    }

    // Which parameters each command takes.
    std::uint32_t allowed = 0;
    switch (action) {
    case -1: allowed = bit('F'); break;
    case g(0):
    case g(1): allowed = kAxes | bit('F'); break;
    case g(2):
    case g(3): allowed = kAxes | bit('F') | bit('I') | bit('J') | bit('R'); break;
    case g(4): allowed = bit('P') | bit('S'); break;
    case g(28): allowed = kAxes; break;
    case g(92): allowed = kAxes; break;
    case m(280): allowed = bit('P') | bit('S'); break;
    case m(110): allowed = bit('N'); break;
    case m(2):
    case m(30):
    case m(17):
    case m(18):
    case m(84):
    case m(114):
    case m(115):
    case m(119):
    case m(400): allowed = 0; break;
    default: error(begin, end, actionCol, "unsupported command " + commandName(action)); return;
    }
    if (const std::uint32_t extra = b.seen & ~allowed) {
        char first = 0;
        for (int i = 0; i < 26; ++i)
            if ((extra & (1u << i)) && (first == 0 || b.col[i] < b.c(first)))
                first = static_cast<char>('A' + i);
        error(begin, end, b.c(first),
              action < 0 ? std::string("'") + first + "' without a command"
                         : std::string("'") + first + "' is not a parameter of " + commandName(action));
        return;
    }
    // Every parameter except G28's axis flags needs a number.
    if (action != g(28)) {
        if (const std::uint32_t bare = b.seen & ~b.valued) {
            for (int i = 0; i < 26; ++i)
                if (bare & (1u << i)) {
                    error(begin, end, b.col[i], std::string("'") + static_cast<char>('A' + i) + "' needs a number");
                    return;
                }
        }
    }

    double feed = feedMmPerS_;
    if (b.has('F')) {
        if (!(b.v('F') > 0)) {
            error(begin, end, b.c('F'), "feed rate F must be positive");
            return;
        }
        feed = b.v('F') * unit / 60.0;  // F is in units per minute
    }

    auto targetOf = [&]() {
        Eigen::Vector3d t = pos_;
        for (int i = 0; i < 3; ++i) {
            const char l = static_cast<char>('X' + i);
            if (b.has(l)) {
                const double v = b.v(l) * unit;
                t[i] = relative ? pos_[i] + v : v + offset_[i];
            }
        }
        return t;
    };
    auto commit = [&]() {
        unitMm_ = unit;
        relative_ = relative;
        feedMmPerS_ = feed;
        if (opt_.keepComments)
            for (int i = 0; i < b.commentCount; ++i)
                if (!b.comments[i].empty())
                    program_.addComment(b.comments[i], lineNo_);
    };

    switch (action) {
    case -1: commit(); return;
    case g(0):
    case g(1): {
        if (action == g(1) && !(feed > 0) && (b.seen & kAxes)) {
            error(begin, end, actionCol, "no feed rate: give F on or before the first G1");
            return;
        }
        const Eigen::Vector3d t = targetOf();
        motion_ = action;
        commit();
        if (b.seen & kAxes)
            emitMove(t, action == g(0));
        return;
    }
    case g(2):
    case g(3): {
        if (!(feed > 0) && (b.seen & (kAxes | bit('I') | bit('J') | bit('R')))) {
            error(begin, end, actionCol, "no feed rate: give F on or before the first G2/G3");
            return;
        }
        if (!(b.seen & (kAxes | bit('I') | bit('J') | bit('R')))) {
            motion_ = action;
            commit();
            return;
        }
        const double savedUnit = unitMm_;
        const bool savedRelative = relative_;
        const double savedFeed = feedMmPerS_;
        unitMm_ = unit;
        relative_ = relative;
        const Eigen::Vector3d t = targetOf();
        const std::size_t before = errorCount_;
        const std::size_t stepsBefore = program_.steps.size();
        feedMmPerS_ = feed;
        emitArc(begin, end, b, action == g(2), t);
        if (errorCount_ != before) {
            program_.steps.resize(stepsBefore);
            unitMm_ = savedUnit;
            relative_ = savedRelative;
            feedMmPerS_ = savedFeed;
            return;
        }
        motion_ = action;
        return;
    }
    case g(4): {
        if (b.has('P') == b.has('S')) {
            error(begin, end, actionCol, "G4 needs one of P (milliseconds) or S (seconds)");
            return;
        }
        const double s = b.has('P') ? b.v('P') / 1000.0 : b.v('S');
        if (s < 0) {
            error(begin, end, b.has('P') ? b.c('P') : b.c('S'), "dwell time must not be negative");
            return;
        }
        commit();
        program_.steps.push_back(Step::dwell(s, lineNo_));
        return;
    }
    case g(28):
        commit();
        program_.steps.push_back(Step::home(lineNo_));
        pos_ = opt_.homeMm;
        offset_.setZero();
        return;
    case g(92): {
        if (!(b.seen & kAxes)) {
            error(begin, end, actionCol, "G92 needs at least one of X, Y, Z");
            return;
        }
        for (int i = 0; i < 3; ++i) {
            const char l = static_cast<char>('X' + i);
            if (b.has(l))
                offset_[i] = pos_[i] - b.v(l) * unit;
        }
        commit();
        return;
    }
    case m(280): {
        if (!b.has('P') || !b.has('S')) {
            error(begin, end, actionCol, "M280 needs P (servo) and S (angle)");
            return;
        }
        const double servo = b.v('P');
        if (servo < 0 || servo > 255 || servo != std::floor(servo)) {
            error(begin, end, b.c('P'), "servo index P must be a whole number 0..255");
            return;
        }
        const double angle = b.v('S');
        if (angle < 0 || angle > 180) {
            error(begin, end, b.c('S'), "servo angle S must lie in 0..180 degrees");
            return;
        }
        commit();
        const bool close = std::abs(angle - opt_.gripperClosedDeg) < std::abs(angle - opt_.gripperOpenDeg);
        program_.steps.push_back(Step::gripper(close, static_cast<int>(servo), angle, lineNo_));
        return;
    }
    case m(110):
        if (!b.has('N')) {
            error(begin, end, actionCol, "M110 needs N (the line number)");
            return;
        }
        {
            // The same range as a leading N word: the next expected number must fit a long.
            const double n = b.v('N');
            if (n < 0 || n != std::floor(n) || n > 2147483646.0) {
                error(begin, end, b.c('N'), "M110 line number N must be a whole number 0..2147483646");
                return;
            }
            commit();
            nextLineNumber_ = static_cast<long>(n) + 1;
        }
        return;
    case m(2):
    case m(30):
        commit();
        ended_ = true;
        return;
    default: commit(); return;  // M17, M18, M84, M114, M115, M119, M400: device commands, no program step
    }
}

void GcodeParser::emitMove(const Eigen::Vector3d& t, bool rapid) {
    Step s = Step::move(t, feedMmPerS_, rapid, lineNo_);
    if (opt_.penMoves && t.x() == pos_.x() && t.y() == pos_.y() && t.z() != pos_.z())
        s.kind = t.z() < pos_.z() ? StepKind::PenDown : StepKind::PenUp;
    program_.steps.push_back(s);
    pos_ = t;
}

// G2/G3 in the XY plane, optionally a helix in Z, to chords. With radius r, a chord spanning the
// angle φ lies at most r(1 − cos(φ/2)) from the arc, so φ ≤ 2·acos(1 − tol/r) keeps the tolerance.
void GcodeParser::emitArc(const char* begin, const char* end, Block& b, bool clockwise, const Eigen::Vector3d& t) {
    const Eigen::Vector2d start = pos_.head<2>();
    const Eigen::Vector2d stop = t.head<2>();
    Eigen::Vector2d centre;
    const double unit = unitMm_;
    if (b.has('R')) {
        if (b.has('I') || b.has('J')) {
            error(begin, end, b.c('R'), "arc needs I/J or R, not both");
            return;
        }
        double r = b.v('R') * unit;
        const Eigen::Vector2d d = stop - start;
        const double chord = d.norm();
        if (chord < 1e-9) {
            error(begin, end, b.c('R'), "an arc given by R needs distinct start and end points");
            return;
        }
        if (r == 0) {
            error(begin, end, b.c('R'), "arc radius R must not be zero");
            return;
        }
        const double half = chord / 2;
        double h2 = r * r - half * half;
        if (h2 < 0) {
            if (half - std::abs(r) > opt_.arcRadiusToleranceMm) {
                error(begin, end, b.c('R'),
                      "arc radius " + formatNumber(std::abs(r)) + " mm is too small for the chord of " +
                          formatNumber(chord) + " mm");
                return;
            }
            h2 = 0;
        }
        // The centre lies on the chord's perpendicular bisector; to the right of start→end for a
        // clockwise arc shorter than half a turn, mirrored for G3 and for negative R (the long way).
        const Eigen::Vector2d right(d.y() / chord, -d.x() / chord);
        double side = clockwise ? 1.0 : -1.0;
        if (r < 0)
            side = -side;
        centre = start + d / 2 + side * std::sqrt(h2) * right;
    } else {
        if (!b.has('I') && !b.has('J')) {
            error(begin, end, b.actionCol ? b.actionCol : 1, "arc needs I and J (centre offset) or R (radius)");
            return;
        }
        centre = start + Eigen::Vector2d(b.has('I') ? b.v('I') * unit : 0, b.has('J') ? b.v('J') * unit : 0);
    }
    const double r0 = (start - centre).norm();
    const double r1 = (stop - centre).norm();
    if (r0 < 1e-9) {
        error(begin, end, b.has('I') ? b.c('I') : b.c('J'), "arc radius is zero");
        return;
    }
    if (std::abs(r0 - r1) > opt_.arcRadiusToleranceMm) {
        error(begin, end, b.has('I') ? b.c('I') : b.c('J'),
              "arc end is not on the circle: radius " + formatNumber(r0) + " mm at the start, " + formatNumber(r1) +
                  " mm at the end");
        return;
    }
    constexpr double kTwoPi = 2 * std::numbers::pi;
    const double a0 = std::atan2(start.y() - centre.y(), start.x() - centre.x());
    const double a1 = std::atan2(stop.y() - centre.y(), stop.x() - centre.x());
    double sweep = a1 - a0;
    if (clockwise) {
        while (sweep >= -1e-12)
            sweep -= kTwoPi;
    } else {
        while (sweep <= 1e-12)
            sweep += kTwoPi;
    }
    const double r = std::max(r0, r1);
    const double tol = opt_.arcToleranceMm;
    const double maxStep = tol >= r ? std::numbers::pi / 2 : std::min(std::numbers::pi / 2, 2 * std::acos(1 - tol / r));
    const double count = std::ceil(std::abs(sweep) / maxStep);
    if (count > 1e6) {
        error(begin, end, 1, "arc would need more than 1000000 segments for the chord tolerance");
        return;
    }
    if (opt_.keepComments)
        for (int i = 0; i < b.commentCount; ++i)
            if (!b.comments[i].empty())
                program_.addComment(b.comments[i], lineNo_);
    const int n = std::max(1, static_cast<int>(count));
    const Eigen::Vector3d from = pos_;
    for (int k = 1; k < n; ++k) {
        const double f = static_cast<double>(k) / n;
        const double a = a0 + sweep * f;
        const double rr = r0 + (r1 - r0) * f;
        const Eigen::Vector3d p(centre.x() + rr * std::cos(a), centre.y() + rr * std::sin(a),
                                from.z() + (t.z() - from.z()) * f);
        program_.steps.push_back(Step::move(p, feedMmPerS_, false, lineNo_));
    }
    program_.steps.push_back(Step::move(t, feedMmPerS_, false, lineNo_));
    pos_ = t;
}

GcodeParse parseGcode(std::istream& in, const GcodeOptions& options) {
    GcodeParser parser(options);
    std::string buffer(1 << 16, '\0');
    while (in) {
        in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
        const std::streamsize got = in.gcount();
        if (got <= 0)
            break;
        parser.feed(std::string_view(buffer.data(), static_cast<std::size_t>(got)));
    }
    parser.finish();
    GcodeParse out;
    out.program = parser.drain();
    out.errors = parser.errors();
    out.errorCount = parser.errorCount();
    return out;
}

GcodeParse parseGcode(std::string_view text, const GcodeOptions& options) {
    GcodeParser parser(options);
    parser.feed(text);
    parser.finish();
    GcodeParse out;
    out.program = parser.drain();
    out.errors = parser.errors();
    out.errorCount = parser.errorCount();
    return out;
}

GcodeParse parseGcodeFile(const std::string& path, const GcodeOptions& options) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        GcodeParse out;
        GcodeError e;
        e.reason = "cannot open " + path;
        out.errors.push_back(e);
        out.errorCount = 1;
        return out;
    }
    return parseGcode(in, options);
}

} // namespace delta
