// G-code writer: one line per step, coordinates trimmed to the shortest fixed-point text.
#include "core/program/gcode_writer.h"

#include "core/base/number_format.h"
#include "core/program/gcode_parser.h"

#include <array>
#include <ostream>
#include <sstream>

namespace delta {

unsigned gcodeChecksum(std::string_view text) {
    unsigned x = 0;
    for (char c : text)
        x ^= static_cast<unsigned char>(c);
    return x;
}

namespace {

// What the written lines have made modal: the last text per axis and the feed.
struct Modal {
    std::array<std::string, 3> written; // last written text per axis
    bool known = false;                 // false: the next move writes every axis
    std::string feedText;               // last written F
    bool feedFromRapid = false;         // ... and it was written on a G0
};

// "; text", or ";text" when the space would make a comment that filled its line too long for the
// parser to read back (the parser trims the space either way). Line breaks become spaces.
std::string commentLine(std::string_view comment) {
    std::string text(comment);
    for (char& c : text)
        if (c == '\n' || c == '\r')
            c = ' ';
    const char* lead = text.size() + 2 > GcodeOptions{}.maxLineLength ? ";" : "; ";
    return lead + text;
}

// G0/G1 with the axes that changed (at least X) and F when it changed.
std::string moveLine(const Step& s, int decimals, Modal& m) {
    constexpr char kAxis[3] = {'X', 'Y', 'Z'};
    std::string line = s.rapid ? "G0" : "G1";
    bool any = false;
    for (int i = 0; i < 3; ++i) {
        const std::string v = formatNumber(s.target[i], decimals);
        if (!m.known || v != m.written[i]) {
            line += ' ';
            line += kAxis[i];
            line += v;
            m.written[i] = v;
            any = true;
        }
    }
    if (!any) {
        line += " X";
        line += m.written[0];
    }
    m.known = true;
    // After a G0 with F, the next G1 repeats its F: firmware that runs G0 at its own speed
    // limit may not take G0's F as the modal feed (docs/protocol.md), Marlin does.
    const std::string f = formatNumber(s.feedMmPerS * 60.0, decimals);
    if (s.feedMmPerS > 0 && (f != m.feedText || (!s.rapid && m.feedFromRapid))) {
        line += " F";
        line += f;
        m.feedText = f;
        m.feedFromRapid = s.rapid;
    }
    return line;
}

} // namespace

void writeGcode(std::ostream& out, const Program& program, const GcodeWriteOptions& options) {
    long lineNumber = 0;
    auto emit = [&](const std::string& text) {
        if (options.lineNumbers) {
            std::string framed = "N" + std::to_string(++lineNumber) + " " + text;
            out << framed << '*' << gcodeChecksum(framed) << '\n';
        } else {
            out << text << '\n';
        }
    };
    if (options.header) {
        emit("G21");
        emit("G90");
    }
    Modal modal;
    for (const Step& s : program.steps) {
        switch (s.kind) {
        case StepKind::Comment:
            if (options.lineNumbers)
                out << commentLine(program.commentText(s)) << '\n'; // not numbered: never reach the wire
            else
                emit(commentLine(program.commentText(s)));
            break;
        case StepKind::Move:
        case StepKind::PenDown:
        case StepKind::PenUp:
            emit(moveLine(s, options.decimals, modal));
            break;
        case StepKind::GripperClose:
        case StepKind::GripperOpen:
            emit("M280 P" + std::to_string(int(s.servo)) + " S" + formatNumber(s.angleDeg, options.decimals));
            break;
        case StepKind::Dwell:
            emit("G4 S" + formatNumber(s.dwellS, options.decimals));
            break;
        case StepKind::Home:
            emit("G28");
            modal.known = false;
            break;
        }
    }
}

std::string toGcode(const Program& program, const GcodeWriteOptions& options) {
    std::ostringstream os;
    writeGcode(os, program, options);
    return os.str();
}

} // namespace delta
