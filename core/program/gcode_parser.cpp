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

constexpr std::uint32_t bit(char letter) {
    return 1u << (letter - 'A');
}
constexpr std::uint32_t kAxes = bit('X') | bit('Y') | bit('Z');
constexpr std::uint32_t kParams = kAxes | bit('F') | bit('I') | bit('J') | bit('R') | bit('P') | bit('S') | bit('N');

// Command codes: G and M numbers times ten (G38.2 → 382), M offset so that they never meet G.
constexpr int kM = 100000;
constexpr int g(int n) {
    return n * 10;
}
constexpr int m(int n) {
    return kM + n * 10;
}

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

inline bool isSpace(char c) {
    return c == ' ' || c == '\t' || c == '\r';
}

std::string_view trim(const char* b, const char* e) {
    while (b < e && isSpace(*b))
        ++b;
    while (e > b && isSpace(e[-1]))
        --e;
    return {b, static_cast<std::size_t>(e - b)};
}

} // namespace

struct GcodeParser::Block {
    const char* begin = nullptr; // the line, for error messages and the checksum
    const char* end = nullptr;
    std::uint32_t seen = 0;   // parameter letters present
    std::uint32_t valued = 0; // ... and those that had a number
    double value[26];
    std::uint32_t col[26];
    int action = -1; // the one command of the line (code as above), −1 if none; the modal motion after resolveAction
    std::uint32_t actionCol = 0;
    std::array<int, 6> settings{};
    int settingCount = 0;
    bool hasN = false;
    long n = 0;
    std::array<std::string_view, 8> comments{};
    int commentCount = 0;
    // The modal values this line runs with (its G20/G21, G90/G91 and F applied), set by execute.
    double unit = 1.0;
    bool relative = false;
    double feed = 0;

    bool has(char l) const { return seen & bit(l); }
    double v(char l) const { return value[l - 'A']; }
    std::uint32_t c(char l) const { return col[l - 'A']; }
    std::uint32_t colOf(const char* q) const { return static_cast<std::uint32_t>(q - begin + 1); }
    void addComment(const char* b, const char* e) {
        if (commentCount < static_cast<int>(comments.size()))
            comments[commentCount++] = trim(b, e);
    }
};

// One word as read: its letter, its number if any, and where both stand on the line.
struct GcodeParser::Word {
    char letter = 0;
    bool hasValue = false;
    double value = 0;
    std::uint32_t wordCol = 0;
    std::uint32_t numberCol = 0;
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

// Errors are the rare path: kept out of line so the per-line steps inline into scan and execute.
[[gnu::cold, gnu::noinline]] void GcodeParser::error(const char* begin, const char* end, std::uint32_t column,
                                                     std::string reason) {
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

void GcodeParser::feedLine(std::string_view line, std::uint32_t lineNo) {
    carry_.clear();
    carryTooLong_ = false;
    lineNo_ = lineNo > 0 ? lineNo - 1 : 0;
    parseLine(line.data(), line.data() + line.size());
}

[[gnu::cold, gnu::noinline]] void GcodeParser::error(const Block& b, std::uint32_t column, std::string reason) {
    error(b.begin, b.end, column, std::move(reason));
}

void GcodeParser::parseLine(const char* begin, const char* end) {
    ++lineNo_;
    lastLineArc_ = false;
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
    b.begin = begin;
    b.end = end;
    if (scan(b))
        execute(b);
}

// ---- scan: the line into words, comments, line number and checksum ----

// Splits the line into words, comments, line number and checksum; false after reporting an error.
bool GcodeParser::scan(Block& b) {
    const char* p = b.begin;
    const char* const end = b.end;
    bool anyWord = false;
    while (p < end) {
        const char ch = *p;
        if (isSpace(ch)) {
            ++p;
            continue;
        }
        if (ch == ';') {
            b.addComment(p + 1, end);
            break;
        }
        if (ch == '(') {
            p = scanParenComment(b, p);
            if (!p)
                return false;
            continue;
        }
        if (ch == '*')
            return scanChecksum(b, p);
        Word w;
        p = readWord(b, p, w);
        if (!p || !storeWord(b, w, anyWord))
            return false;
        anyWord = true;
    }
    return true;
}

// "( ... )" at p: stored as a comment; returns the byte after ')', nullptr when it is not closed.
const char* GcodeParser::scanParenComment(Block& b, const char* p) {
    const char* close = static_cast<const char*>(std::memchr(p, ')', static_cast<std::size_t>(b.end - p)));
    if (!close) {
        error(b, b.colOf(p), "comment '(' is not closed");
        return nullptr;
    }
    b.addComment(p + 1, close);
    return close + 1;
}

// "*<sum>" at star ends the line (only a ';' comment may follow); Marlin's checksum is the XOR of
// every byte before the '*', and it needs a line number.
bool GcodeParser::scanChecksum(Block& b, const char* star) {
    const char* p = star + 1;
    const char* const end = b.end;
    double sum = 0;
    const char* after = parseNumber(p, end, sum);
    if (!after || *p == '-' || *p == '+' || std::memchr(p, '.', static_cast<std::size_t>(after - p)) || sum > 255) {
        error(b, b.colOf(p), "checksum after '*' must be a whole number 0..255");
        return false;
    }
    p = after;
    while (p < end && isSpace(*p))
        ++p;
    if (p < end && *p != ';') {
        error(b, b.colOf(p), "text after the checksum");
        return false;
    }
    if (p < end)
        b.addComment(p + 1, end);
    if (!b.hasN) {
        error(b, b.colOf(star), "checksum without a line number (N)");
        return false;
    }
    const unsigned x = xorBytes(b.begin, star);
    if (x != static_cast<unsigned>(sum)) {
        error(b, b.colOf(star),
              "checksum mismatch: the line says *" + std::to_string(static_cast<unsigned>(sum)) + ", its bytes give *" +
                  std::to_string(x));
        return false;
    }
    return true;
}

// A letter and its optional number at p; returns the byte after the word, nullptr after an error.
[[gnu::always_inline]] const char* GcodeParser::readWord(Block& b, const char* p, Word& w) {
    const char* const end = b.end;
    const char ch = *p;
    w.letter = static_cast<char>(ch & ~0x20);
    if (w.letter < 'A' || w.letter > 'Z') {
        if (static_cast<unsigned char>(ch) >= 0x20 && static_cast<unsigned char>(ch) < 0x7f)
            error(b, b.colOf(p), std::string("unexpected character '") + ch + "'");
        else
            error(b, b.colOf(p),
                  "unexpected byte 0x" + std::string(1, "0123456789abcdef"[(ch >> 4) & 15]) +
                      std::string(1, "0123456789abcdef"[ch & 15]));
        return nullptr;
    }
    w.wordCol = b.colOf(p);
    ++p;
    while (p < end && isSpace(*p))
        ++p;
    w.numberCol = b.colOf(p);
    if (p < end && (static_cast<unsigned char>(*p - '0') < 10 || *p == '.' || *p == '-' || *p == '+')) {
        const char* after = parseNumber(p, end, w.value);
        if (!after || (after < end && (static_cast<unsigned char>(*after - '0') < 10 || *after == '.' ||
                                       *after == '-' || *after == '+' || *after == ','))) {
            error(b, w.numberCol, "malformed number");
            return nullptr;
        }
        p = after;
        w.hasValue = true;
    }
    return p;
}

// Files the word in the block: a G/M command, the leading line number, or a parameter.
[[gnu::always_inline]] bool GcodeParser::storeWord(Block& b, const Word& w, bool anyWordBefore) {
    if (w.letter == 'G' || w.letter == 'M')
        return storeCommand(b, w);
    if (w.letter == 'N' && !anyWordBefore)
        return storeLineNumber(b, w);
    return storeParameter(b, w);
}

[[gnu::always_inline]] bool GcodeParser::storeCommand(Block& b, const Word& w) {
    if (!w.hasValue) {
        error(b, w.wordCol, std::string("'") + w.letter + "' needs a number");
        return false;
    }
    const double tenths = w.value * 10;
    const long code = std::lround(tenths);
    if (w.value < 0 || w.value > 9999 || std::abs(tenths - static_cast<double>(code)) > 1e-6) {
        error(b, w.numberCol, "malformed command number");
        return false;
    }
    const int full = (w.letter == 'M' ? kM : 0) + static_cast<int>(code);
    if (isSetting(full)) {
        if (b.settingCount < static_cast<int>(b.settings.size()))
            b.settings[b.settingCount++] = full;
    } else if (b.action >= 0) {
        error(b, w.wordCol,
              "two commands on one line: '" + commandName(b.action) + "' and '" + commandName(full) + "'");
        return false;
    } else {
        b.action = full;
        b.actionCol = w.wordCol;
    }
    return true;
}

bool GcodeParser::storeLineNumber(Block& b, const Word& w) {
    if (!w.hasValue || w.value < 0 || w.value != std::floor(w.value) || w.value > 2147483647.0) {
        error(b, w.hasValue ? w.numberCol : w.wordCol, "line number N must be a whole number");
        return false;
    }
    b.hasN = true;
    b.n = static_cast<long>(w.value);
    return true;
}

[[gnu::always_inline]] bool GcodeParser::storeParameter(Block& b, const Word& w) {
    const char letter = w.letter;
    if (letter == 'N' && b.action != m(110)) {
        error(b, w.wordCol, "line number N must be the first word");
        return false;
    }
    if (!(kParams & bit(letter))) {
        error(b, w.wordCol, std::string("unsupported word '") + letter + "'");
        return false;
    }
    if (b.seen & bit(letter)) {
        error(b, w.wordCol, std::string("'") + letter + "' appears twice");
        return false;
    }
    b.seen |= bit(letter);
    if (w.hasValue)
        b.valued |= bit(letter);
    b.value[letter - 'A'] = w.value;
    b.col[letter - 'A'] = w.wordCol;
    return true;
}

// ---- execute: the block's command on the modal state ----

// Runs Handler once the line's words are ones it accepts and its F is valid.
template <void (GcodeParser::*Handler)(GcodeParser::Block&)>
[[gnu::always_inline]] inline void GcodeParser::run(Block& b, std::uint32_t words, std::uint32_t bareWords) {
    if (checkWords(b, words, bareWords) && readFeed(b))
        (this->*Handler)(b);
}

// The line's command: after the checks every line passes, one dispatch line per code stating the
// parameter words the command accepts (and, for G28, those that may go without a number) beside its
// handler. A code not listed is an unsupported command.
void GcodeParser::execute(Block& b) {
    if (!checkLineNumber(b)) // a line out of sequence does nothing
        return;
    applySettings(b);
    if (!resolveAction(b))
        return;
    constexpr std::uint32_t kArc = kAxes | bit('F') | bit('I') | bit('J') | bit('R');
    switch (b.action) {
    case -1:
        return run<&GcodeParser::runNoCommand>(b, bit('F'));
    case g(0):
    case g(1):
        return run<&GcodeParser::runLinear>(b, kAxes | bit('F'));
    case g(2):
    case g(3):
        lastLineArc_ = true;
        return run<&GcodeParser::runArc>(b, kArc);
    case g(4):
        return run<&GcodeParser::runDwell>(b, bit('P') | bit('S'));
    case g(28):
        return run<&GcodeParser::runHome>(b, kAxes, kAxes); // axis flags: "G28 X"
    case g(92):
        return run<&GcodeParser::runSetPosition>(b, kAxes);
    case m(280):
        return run<&GcodeParser::runServo>(b, bit('P') | bit('S'));
    case m(110):
        return run<&GcodeParser::runSetLineNumber>(b, bit('N'));
    case m(2):
    case m(30):
        return run<&GcodeParser::runEnd>(b, 0);
    case m(17):
    case m(18):
    case m(84):
    case m(114):
    case m(115):
    case m(119):
    case m(400):
        return run<&GcodeParser::runDeviceOnly>(b, 0);
    default:
        error(b, b.actionCol, "unsupported command " + commandName(b.action));
        return;
    }
}

[[gnu::always_inline]] bool GcodeParser::checkLineNumber(const Block& b) {
    if (!b.hasN || !opt_.checkLineNumbers)
        return true;
    if (nextLineNumber_ >= 0 && b.n != nextLineNumber_ && b.action != m(110)) {
        error(b, 1,
              "line number N" + std::to_string(b.n) + " out of sequence: expected N" + std::to_string(nextLineNumber_));
        return false;
    }
    nextLineNumber_ = b.n + 1;
    return true;
}

// The line's G20/G21 and G90/G91 into b.unit and b.relative (the modal state changes only if the line runs).
[[gnu::always_inline]] void GcodeParser::applySettings(Block& b) const {
    b.unit = unitMm_;
    b.relative = relative_;
    for (int i = 0; i < b.settingCount; ++i) {
        switch (b.settings[i]) {
        case g(20):
            b.unit = 25.4;
            break;
        case g(21):
            b.unit = 1.0;
            break;
        case g(90):
            b.relative = false;
            break;
        case g(91):
            b.relative = true;
            break;
        default:
            break; // G17 (XY plane) and G94 (feed per minute) are how this parser works anyway
        }
    }
}

// Coordinates without a command continue the last motion (G0..G3); false after an error.
[[gnu::always_inline]] bool GcodeParser::resolveAction(Block& b) {
    if (b.action >= 0 || !(b.seen & (kAxes | bit('I') | bit('J') | bit('R'))))
        return true;
    if (motion_ < 0) {
        std::uint32_t col = 0;
        for (char l : {'X', 'Y', 'Z', 'I', 'J', 'R'})
            if (b.has(l) && (col == 0 || b.c(l) < col))
                col = b.c(l);
        error(b, col, "coordinates without a motion command (G0, G1, G2 or G3)");
        return false;
    }
    b.action = motion_;
    b.actionCol = 1;
    return true;
}

// Every word must be one the command accepts, and have a number unless the command lets it go bare.
[[gnu::always_inline]] bool GcodeParser::checkWords(const Block& b, std::uint32_t words, std::uint32_t bareWords) {
    if (const std::uint32_t extra = b.seen & ~words) {
        char first = 0;
        for (int i = 0; i < 26; ++i)
            if ((extra & (1u << i)) && (first == 0 || b.col[i] < b.c(first)))
                first = static_cast<char>('A' + i);
        error(b, b.c(first),
              b.action < 0 ? std::string("'") + first + "' without a command"
                           : std::string("'") + first + "' is not a parameter of " + commandName(b.action));
        return false;
    }
    if (const std::uint32_t bare = b.seen & ~b.valued & ~bareWords) {
        for (int i = 0; i < 26; ++i)
            if (bare & (1u << i)) {
                error(b, b.col[i], std::string("'") + static_cast<char>('A' + i) + "' needs a number");
                return false;
            }
    }
    return true;
}

// F (units per minute) into b.feed in mm/s.
[[gnu::always_inline]] bool GcodeParser::readFeed(Block& b) {
    b.feed = feedMmPerS_;
    if (!b.has('F'))
        return true;
    if (!(b.v('F') > 0)) {
        error(b, b.c('F'), "feed rate F must be positive");
        return false;
    }
    b.feed = b.v('F') * b.unit / 60.0;
    return true;
}

// The line's X Y Z as a robot-frame target (absolute or relative, in the line's unit).
[[gnu::always_inline]] Eigen::Vector3d GcodeParser::targetOf(const Block& b) const {
    Eigen::Vector3d t = pos_;
    for (int i = 0; i < 3; ++i) {
        const char l = static_cast<char>('X' + i);
        if (b.has(l)) {
            const double v = b.v(l) * b.unit;
            t[i] = b.relative ? pos_[i] + v : v + offset_[i];
        }
    }
    return t;
}

[[gnu::always_inline]] void GcodeParser::keepComments(const Block& b) {
    if (opt_.keepComments)
        for (int i = 0; i < b.commentCount; ++i)
            if (!b.comments[i].empty())
                program_.addComment(b.comments[i], lineNo_);
}

// The line ran: its modal values become the parser's, its comments join the program.
[[gnu::always_inline]] void GcodeParser::commitLine(const Block& b) {
    unitMm_ = b.unit;
    relative_ = b.relative;
    feedMmPerS_ = b.feed;
    keepComments(b);
}

// Words: F. A line of settings, feed or comments only.
void GcodeParser::runNoCommand(Block& b) {
    commitLine(b);
}

// G0 / G1. Words: X Y Z F.
[[gnu::always_inline]] void GcodeParser::runLinear(Block& b) {
    if (b.action == g(1) && !(b.feed > 0) && (b.seen & kAxes)) {
        error(b, b.actionCol, "no feed rate: give F on or before the first G1");
        return;
    }
    const Eigen::Vector3d t = targetOf(b);
    motion_ = b.action;
    commitLine(b);
    if (b.seen & kAxes)
        emitMove(t, b.action == g(0));
}

// G2 / G3. Words: X Y Z F and I J (centre offset) or R (radius). A failed arc leaves no step and no
// modal change.
void GcodeParser::runArc(Block& b) {
    const bool anyGeometry = b.seen & (kAxes | bit('I') | bit('J') | bit('R'));
    if (!(b.feed > 0) && anyGeometry) {
        error(b, b.actionCol, "no feed rate: give F on or before the first G2/G3");
        return;
    }
    if (!anyGeometry) {
        motion_ = b.action;
        commitLine(b);
        return;
    }
    const double savedUnit = unitMm_;
    const bool savedRelative = relative_;
    const double savedFeed = feedMmPerS_;
    unitMm_ = b.unit;
    relative_ = b.relative;
    const Eigen::Vector3d t = targetOf(b);
    const std::size_t before = errorCount_;
    const std::size_t stepsBefore = program_.steps.size();
    feedMmPerS_ = b.feed;
    emitArc(b, b.action == g(2), t);
    if (errorCount_ != before) {
        program_.steps.resize(stepsBefore);
        unitMm_ = savedUnit;
        relative_ = savedRelative;
        feedMmPerS_ = savedFeed;
        return;
    }
    motion_ = b.action;
}

// G4. Words: P (milliseconds) or S (seconds).
void GcodeParser::runDwell(Block& b) {
    if (b.has('P') == b.has('S')) {
        error(b, b.actionCol, "G4 needs one of P (milliseconds) or S (seconds)");
        return;
    }
    const double s = b.has('P') ? b.v('P') / 1000.0 : b.v('S');
    if (s < 0) {
        error(b, b.has('P') ? b.c('P') : b.c('S'), "dwell time must not be negative");
        return;
    }
    commitLine(b);
    program_.steps.push_back(Step::dwell(s, lineNo_));
}

// G28. Words: X Y Z as flags (the robot homes all columns together).
void GcodeParser::runHome(Block& b) {
    commitLine(b);
    program_.steps.push_back(Step::home(lineNo_));
    pos_ = opt_.homeMm;
    offset_.setZero();
}

// G92. Words: X Y Z, at least one.
void GcodeParser::runSetPosition(Block& b) {
    if (!(b.seen & kAxes)) {
        error(b, b.actionCol, "G92 needs at least one of X, Y, Z");
        return;
    }
    for (int i = 0; i < 3; ++i) {
        const char l = static_cast<char>('X' + i);
        if (b.has(l))
            offset_[i] = pos_[i] - b.v(l) * b.unit;
    }
    commitLine(b);
}

// M280. Words: P (servo) and S (angle, degrees).
void GcodeParser::runServo(Block& b) {
    if (!b.has('P') || !b.has('S')) {
        error(b, b.actionCol, "M280 needs P (servo) and S (angle)");
        return;
    }
    const double servo = b.v('P');
    if (servo < 0 || servo > 255 || servo != std::floor(servo)) {
        error(b, b.c('P'), "servo index P must be a whole number 0..255");
        return;
    }
    const double angle = b.v('S');
    if (angle < 0 || angle > 180) {
        error(b, b.c('S'), "servo angle S must lie in 0..180 degrees");
        return;
    }
    commitLine(b);
    const bool close = std::abs(angle - opt_.gripperClosedDeg) < std::abs(angle - opt_.gripperOpenDeg);
    program_.steps.push_back(Step::gripper(close, static_cast<int>(servo), angle, lineNo_));
}

// M110. Words: N (the next line number).
void GcodeParser::runSetLineNumber(Block& b) {
    if (!b.has('N')) {
        error(b, b.actionCol, "M110 needs N (the line number)");
        return;
    }
    // The same range as a leading N word: the next expected number must fit a long.
    const double n = b.v('N');
    if (n < 0 || n != std::floor(n) || n > 2147483646.0) {
        error(b, b.c('N'), "M110 line number N must be a whole number 0..2147483646");
        return;
    }
    commitLine(b);
    nextLineNumber_ = static_cast<long>(n) + 1;
}

// M2 / M30. No words. The rest of the input is ignored.
void GcodeParser::runEnd(Block& b) {
    commitLine(b);
    ended_ = true;
}

// M17, M18, M84, M114, M115, M119, M400. No words: device commands, no program step.
void GcodeParser::runDeviceOnly(Block& b) {
    commitLine(b);
}

[[gnu::always_inline]] void GcodeParser::emitMove(const Eigen::Vector3d& t, bool rapid) {
    Step s = Step::move(t, feedMmPerS_, rapid, lineNo_);
    if (opt_.penMoves && t.x() == pos_.x() && t.y() == pos_.y() && t.z() != pos_.z())
        s.kind = t.z() < pos_.z() ? StepKind::PenDown : StepKind::PenUp;
    program_.steps.push_back(s);
    pos_ = t;
}

// The arc's centre in XY from R (on the chord's perpendicular bisector) or from I J; false after an error.
bool GcodeParser::arcCentre(const Block& b, bool clockwise, const Eigen::Vector3d& t, Eigen::Vector2d& centre) {
    const Eigen::Vector2d start = pos_.head<2>();
    const Eigen::Vector2d stop = t.head<2>();
    const double unit = unitMm_;
    if (!b.has('R')) {
        if (!b.has('I') && !b.has('J')) {
            error(b, b.actionCol ? b.actionCol : 1, "arc needs I and J (centre offset) or R (radius)");
            return false;
        }
        centre = start + Eigen::Vector2d(b.has('I') ? b.v('I') * unit : 0, b.has('J') ? b.v('J') * unit : 0);
        return true;
    }
    if (b.has('I') || b.has('J')) {
        error(b, b.c('R'), "arc needs I/J or R, not both");
        return false;
    }
    const double r = b.v('R') * unit;
    const Eigen::Vector2d d = stop - start;
    const double chord = d.norm();
    if (chord < 1e-9) {
        error(b, b.c('R'), "an arc given by R needs distinct start and end points");
        return false;
    }
    if (r == 0) {
        error(b, b.c('R'), "arc radius R must not be zero");
        return false;
    }
    const double half = chord / 2;
    double h2 = r * r - half * half;
    if (h2 < 0) {
        if (half - std::abs(r) > opt_.arcRadiusToleranceMm) {
            error(b, b.c('R'),
                  "arc radius " + formatNumber(std::abs(r)) + " mm is too small for the chord of " +
                      formatNumber(chord) + " mm");
            return false;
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
    return true;
}

// G2/G3 in the XY plane, optionally a helix in Z, to chords. With radius r, a chord spanning the
// angle φ lies at most r(1 − cos(φ/2)) from the arc, so φ ≤ 2·acos(1 − tol/r) keeps the tolerance.
void GcodeParser::emitArc(const Block& b, bool clockwise, const Eigen::Vector3d& t) {
    const Eigen::Vector2d start = pos_.head<2>();
    const Eigen::Vector2d stop = t.head<2>();
    Eigen::Vector2d centre;
    if (!arcCentre(b, clockwise, t, centre))
        return;
    const double r0 = (start - centre).norm();
    const double r1 = (stop - centre).norm();
    if (r0 < 1e-9) {
        error(b, b.has('I') ? b.c('I') : b.c('J'), "arc radius is zero");
        return;
    }
    if (std::abs(r0 - r1) > opt_.arcRadiusToleranceMm) {
        error(b, b.has('I') ? b.c('I') : b.c('J'),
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
        error(b, 1, "arc would need more than 1000000 segments for the chord tolerance");
        return;
    }
    keepComments(b);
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

namespace {
// The end of the input: the parser's last line, its program and errors.
GcodeParse finishParse(GcodeParser& parser) {
    parser.finish();
    GcodeParse out;
    out.program = parser.drain();
    out.errors = parser.errors();
    out.errorCount = parser.errorCount();
    return out;
}
} // namespace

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
    return finishParse(parser);
}

GcodeParse parseGcode(std::string_view text, const GcodeOptions& options) {
    GcodeParser parser(options);
    parser.feed(text);
    return finishParse(parser);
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
