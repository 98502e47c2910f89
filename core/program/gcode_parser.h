// Streaming G-code parser: text (istream or chunks) to core::Program steps, with precise line/column errors.
//
// The dialect is described in docs/gcode.md. The parser keeps only the current line (at most
// maxLineLength bytes) and its modal state; parsed steps accumulate in program() and can be taken
// out with drain() while parsing goes on, so a file of any length is parsed in bounded memory.
#pragma once

#include "core/program/program.h"

#include <cstdint>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

namespace delta {

struct GcodeOptions {
    double arcToleranceMm = 0.01;       // G2/G3: largest distance of a chord from the true arc
    double arcRadiusToleranceMm = 0.05; // G2/G3 with I J: start and end radius may differ this much
    Eigen::Vector3d startMm{0, 0, 300}; // position before the first line
    Eigen::Vector3d homeMm{0, 0, 300};  // position after G28 (see homePositionMm() for a profile's)
    bool penMoves = true;               // a move that changes only Z becomes PenDown (down) / PenUp (up)
    int gripperServo = 0;               // M280 P on this servo is the gripper ...
    double gripperOpenDeg = 40;         // ... and an angle nearer this one is a release (GripperOpen)
    double gripperClosedDeg = 100;      // ... nearer this one a grip (GripperClose)
    bool keepComments = true;           // comments become Comment steps
    bool checkLineNumbers = false;      // N words must count up by one (M110 N sets the next)
    std::size_t maxLineLength = 4096;   // longer lines are an error (bounded memory)
    std::size_t maxErrors = 100;        // errors after this many are counted, not stored
};

struct GcodeError {
    std::uint32_t line = 0;   // 1-based
    std::uint32_t column = 0; // 1-based byte column of the offending word or character
    std::string lineText;     // the line as read (shortened past 80 characters)
    std::string reason;
    // "line 12, column 5: 'G1 X1..2': malformed number", prefixed by "<source>: " when given.
    std::string toString(std::string_view source = {}) const;
};

class GcodeParser {
public:
    explicit GcodeParser(GcodeOptions options = {});

    // Parses the complete lines in `chunk`; a trailing partial line is kept for the next call.
    void feed(std::string_view chunk);
    // Parses a last line that had no newline. Call once at the end of the input.
    void finish();
    // Parses `line` (one complete line without its newline) as source line `lineNo`: several lines of a source
    // line (core/program/cam_lines.h's canonical lines) keep its number. Any partial line fed before is dropped.
    void feedLine(std::string_view line, std::uint32_t lineNo);

    const Program& program() const { return program_; }
    // The steps parsed so far (with their comment texts); the parser keeps its modal state.
    Program drain();
    // The same into `out` (its old steps are dropped; its buffers are reused by the parser, so a
    // consumer draining after every chunk allocates nothing once warmed up).
    void drainInto(Program& out);

    const std::vector<GcodeError>& errors() const { return errors_; }
    std::size_t errorCount() const { return errorCount_; }
    bool ok() const { return errorCount_ == 0; }
    std::uint32_t linesRead() const { return lineNo_; }
    // Whether the last line parsed was an arc: a G2/G3 given, or coordinates while G2/G3 is the modal motion (also
    // when the arc then failed: the line was one all the same).
    bool lastLineArc() const { return lastLineArc_; }
    // The modal distance mode: G91 (true) or G90.
    bool relative() const { return relative_; }

private:
    struct Block; // one line's words, comments and line number
    struct Word;  // one word as read
    void parseLine(const char* begin, const char* end);

    // scan: the line into a Block (false after reporting an error). The steps marked inline are
    // defined (always inlined) in gcode_parser.cpp only: they run for every word of every line.
    bool scan(Block& b);
    const char* scanParenComment(Block& b, const char* p);
    bool scanChecksum(Block& b, const char* star);
    inline const char* readWord(Block& b, const char* p, Word& w);
    inline bool storeWord(Block& b, const Word& w, bool anyWordBefore);
    inline bool storeCommand(Block& b, const Word& w);
    bool storeLineNumber(Block& b, const Word& w);
    inline bool storeParameter(Block& b, const Word& w);

    // execute: the checks every line passes, then the command's handler.
    void execute(Block& b);
    inline bool checkLineNumber(const Block& b);
    inline void applySettings(Block& b) const;
    inline bool resolveAction(Block& b);
    inline bool checkWords(const Block& b, std::uint32_t words, std::uint32_t bareWords);
    // The checks of the words (`words` accepted, `bareWords` may have no number), then Handler.
    template <void (GcodeParser::*Handler)(Block&)>
    inline void run(Block& b, std::uint32_t words, std::uint32_t bareWords = 0);
    inline bool readFeed(Block& b);
    inline Eigen::Vector3d targetOf(const Block& b) const;
    inline void keepComments(const Block& b);
    inline void commitLine(const Block& b);

    // One handler per command (execute's dispatch states the words each accepts).
    void runNoCommand(Block& b);
    inline void runLinear(Block& b);
    void runArc(Block& b);
    void runDwell(Block& b);
    void runHome(Block& b);
    void runSetPosition(Block& b);
    void runServo(Block& b);
    void runSetLineNumber(Block& b);
    void runEnd(Block& b);
    void runDeviceOnly(Block& b);

    inline void emitMove(const Eigen::Vector3d& target, bool rapid);
    bool arcCentre(const Block& b, bool clockwise, const Eigen::Vector3d& target, Eigen::Vector2d& centre);
    void emitArc(const Block& b, bool clockwise, const Eigen::Vector3d& target);
    void error(const char* begin, const char* end, std::uint32_t column, std::string reason);
    void error(const Block& b, std::uint32_t column, std::string reason);

    GcodeOptions opt_;
    Program program_;
    std::vector<GcodeError> errors_;
    std::size_t errorCount_ = 0;
    std::string carry_;
    bool carryTooLong_ = false;
    std::uint32_t lineNo_ = 0;
    bool lastLineArc_ = false;

    // Modal state.
    Eigen::Vector3d pos_;             // current position, robot frame [mm]
    Eigen::Vector3d offset_{0, 0, 0}; // G92: robot frame = program coordinates + offset
    double unitMm_ = 1.0;             // G21: 1, G20: 25.4
    bool relative_ = false;           // G91
    int motion_ = -1;                 // last G0..G3, −1 before any
    double feedMmPerS_ = 0;           // 0 until an F word
    long nextLineNumber_ = -1;        // checkLineNumbers: the expected N (−1: any)
    bool ended_ = false;              // after M2/M30 the rest is ignored
};

struct GcodeParse {
    Program program;
    std::vector<GcodeError> errors;
    std::size_t errorCount = 0;
    bool ok() const { return errorCount == 0; }
    // Every stored error as one string per line, prefixed by `source`.
    std::string errorText(std::string_view source = {}) const;
};

GcodeParse parseGcode(std::istream& in, const GcodeOptions& options = {});
GcodeParse parseGcode(std::string_view text, const GcodeOptions& options = {});
// Reads the file in chunks; a file that cannot be opened is one error on line 0.
GcodeParse parseGcodeFile(const std::string& path, const GcodeOptions& options = {});

} // namespace delta
