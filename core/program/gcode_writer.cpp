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

void writeGcode(std::ostream& out, const Program& program, const GcodeWriteOptions& options) {
    long lineNumber = 0;
    std::string line;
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
    std::array<std::string, 3> written; // last written text per axis
    bool known = false;                 // false: the next move writes every axis
    std::string feedText;               // last written F
    bool feedFromRapid = false;         // ... and it was written on a G0
    constexpr char kAxis[3] = {'X', 'Y', 'Z'};
    for (const Step& s : program.steps) {
        line.clear();
        switch (s.kind) {
        case StepKind::Comment: {
            std::string text(program.commentText(s));
            for (char& c : text)
                if (c == '\n' || c == '\r')
                    c = ' ';
            // "; text", or ";text" when the space would make a comment that filled its line too
            // long for the parser to read back (the parser trims the space either way).
            const char* lead = text.size() + 2 > GcodeOptions{}.maxLineLength ? ";" : "; ";
            if (options.lineNumbers) {
                out << lead << text << '\n'; // comments are not numbered: they never reach the wire
                continue;
            }
            line = lead + text;
            break;
        }
        case StepKind::Move:
        case StepKind::PenDown:
        case StepKind::PenUp: {
            line = s.rapid ? "G0" : "G1";
            bool any = false;
            for (int i = 0; i < 3; ++i) {
                const std::string v = formatNumber(s.target[i], options.decimals);
                if (!known || v != written[i]) {
                    line += ' ';
                    line += kAxis[i];
                    line += v;
                    written[i] = v;
                    any = true;
                }
            }
            if (!any) {
                line += " X";
                line += written[0];
            }
            known = true;
            // After a G0 with F, the next G1 repeats its F: firmware that runs G0 at its own speed
            // limit may not take G0's F as the modal feed (docs/protocol.md), Marlin does.
            const std::string f = formatNumber(s.feedMmPerS * 60.0, options.decimals);
            if (s.feedMmPerS > 0 && (f != feedText || (!s.rapid && feedFromRapid))) {
                line += " F";
                line += f;
                feedText = f;
                feedFromRapid = s.rapid;
            }
            break;
        }
        case StepKind::GripperClose:
        case StepKind::GripperOpen:
            line = "M280 P" + std::to_string(int(s.servo)) + " S" + formatNumber(s.angleDeg, options.decimals);
            break;
        case StepKind::Dwell:
            line = "G4 S" + formatNumber(s.dwellS, options.decimals);
            break;
        case StepKind::Home:
            line = "G28";
            known = false;
            break;
        }
        emit(line);
    }
}

std::string toGcode(const Program& program, const GcodeWriteOptions& options) {
    std::ostringstream os;
    writeGcode(os, program, options);
    return os.str();
}

} // namespace delta
