// libFuzzer target: the G-code parser must never crash, must give the same result whole and in chunks, and write→parse
// must be stable.
#include "core/program/gcode_parser.h"
#include "core/program/gcode_writer.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace {

void check(bool ok, const char* what) {
    if (!ok) {
        std::fprintf(stderr, "fuzz_gcode_parser: %s\n", what);
        std::abort();
    }
}

bool tame(const delta::Program& p) {
    // Numbers the writer prints within the line-length limit (fixed notation, no exponent).
    for (const delta::Step& s : p.steps) {
        if (s.isMove() && !(s.target.cwiseAbs().maxCoeff() < 1e9 && s.feedMmPerS < 1e9 && s.feedMmPerS > 1e-3))
            return false;
        if (s.kind == delta::StepKind::Dwell && !(s.dwellS < 1e9))
            return false;
    }
    return true;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    delta::GcodeOptions options;
    options.maxLineLength = 256;
    options.maxErrors = 8;
    options.arcToleranceMm = 0.5; // fewer chords per arc: more inputs per second, same code paths
    options.checkLineNumbers = size > 0 && (data[0] & 1);
    const delta::GcodeParse whole = delta::parseGcode(text, options);

    // Streaming: chunks of a size taken from the input give the same steps and errors.
    const std::size_t chunk = size > 1 ? 1 + data[size - 1] % 13 : 1;
    delta::GcodeParser streamed(options);
    for (std::size_t i = 0; i < size; i += chunk)
        streamed.feed(text.substr(i, chunk));
    streamed.finish();
    check(streamed.errorCount() == whole.errorCount, "chunked parse: different error count");
    check(streamed.program().steps.size() == whole.program.steps.size(), "chunked parse: different step count");
    for (std::size_t i = 0; i < whole.errors.size(); ++i)
        check(streamed.errors()[i].toString() == whole.errors[i].toString(), "chunked parse: different error");
    check(delta::compareProgram(whole.program, streamed.program(), 0).empty(), "chunked parse: different steps");

    // What the writer makes parses without error, and writing that again gives the same text.
    if (tame(whole.program)) {
        // Read back as the writer promises: with the parser's default line limit (a comment that
        // filled a 256-byte line comes back as "; " and the comment: one byte longer).
        delta::GcodeOptions plain = options;
        plain.checkLineNumbers = false;
        plain.maxLineLength = delta::GcodeOptions{}.maxLineLength;
        const std::string once = delta::toGcode(whole.program);
        const delta::GcodeParse again = delta::parseGcode(once, plain);
        check(again.ok(), "written G-code does not parse");
        const std::string twice = delta::toGcode(again.program);
        const delta::GcodeParse third = delta::parseGcode(twice, plain);
        check(third.ok() && delta::toGcode(third.program) == twice, "write/parse is not stable");
    }
    return 0;
}
