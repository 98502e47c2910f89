// Benchmark of the G-code parser (lines per second on one core) and of the writer, on typical drawing/CAM lines.
#include "core/program/gcode_parser.h"
#include "core/program/gcode_writer.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <string>

namespace {

// A CAM-like job: mostly G1 lines with two or three coordinates, some feeds, pen moves, comments.
std::string makeJob(int lines) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> xy(-80, 80);
    std::string text;
    text.reserve(static_cast<std::size_t>(lines) * 28);
    char buf[96];
    for (int i = 0; i < lines; ++i) {
        const int kind = i % 50;
        if (kind == 0)
            text += "; stroke\n";
        else if (kind == 1)
            text += "G0 Z20 F6000\n";
        else if (kind == 2)
            text += "G1 Z5 F600\n";
        else {
            std::snprintf(buf, sizeof buf, "G1 X%.3f Y%.3f%s\n", xy(rng), xy(rng), kind == 3 ? " F1200" : "");
            text += buf;
        }
    }
    return text;
}

void BM_ParseGcode(benchmark::State& state) {
    const int lines = static_cast<int>(state.range(0));
    const std::string text = makeJob(lines);
    delta::GcodeOptions options;
    options.keepComments = true;
    delta::Program batch;
    for (auto _ : state) {
        delta::GcodeParser parser(options);
        // Streamed in 64 KiB chunks, draining the steps as a consumer would.
        std::size_t steps = 0;
        for (std::size_t i = 0; i < text.size(); i += 65536) {
            parser.feed(std::string_view(text).substr(i, 65536));
            parser.drainInto(batch);
            steps += batch.steps.size();
        }
        parser.finish();
        parser.drainInto(batch);
        steps += batch.steps.size();
        benchmark::DoNotOptimize(steps);
        if (!parser.ok())
            state.SkipWithError("parse error");
    }
    state.SetItemsProcessed(state.iterations() * lines);
    state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(text.size()));
    state.counters["lines/s"] =
        benchmark::Counter(static_cast<double>(lines), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ParseGcode)->Arg(1 << 20)->Unit(benchmark::kMillisecond);

// The same with Marlin framing (N and checksum on every line): the checksum pass included.
void BM_ParseGcodeChecksummed(benchmark::State& state) {
    const int lines = static_cast<int>(state.range(0));
    const delta::GcodeParse parsed = delta::parseGcode(makeJob(lines));
    delta::GcodeWriteOptions w;
    w.lineNumbers = true;
    const std::string text = delta::toGcode(parsed.program, w);
    delta::Program batch;
    for (auto _ : state) {
        delta::GcodeParser parser;
        for (std::size_t i = 0; i < text.size(); i += 65536) {
            parser.feed(std::string_view(text).substr(i, 65536));
            parser.drainInto(batch);
        }
        parser.finish();
        parser.drainInto(batch);
        benchmark::DoNotOptimize(batch.steps.data());
        if (!parser.ok())
            state.SkipWithError("parse error");
    }
    state.counters["lines/s"] = benchmark::Counter(static_cast<double>(std::count(text.begin(), text.end(), '\n')),
                                                   benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ParseGcodeChecksummed)->Arg(1 << 20)->Unit(benchmark::kMillisecond);

// Writing G-code from a parsed program.
void BM_WriteGcode(benchmark::State& state) {
    const delta::GcodeParse parsed = delta::parseGcode(makeJob(static_cast<int>(state.range(0))));
    for (auto _ : state) {
        std::string text = delta::toGcode(parsed.program);
        benchmark::DoNotOptimize(text.data());
    }
    state.counters["steps/s"] = benchmark::Counter(static_cast<double>(parsed.program.steps.size()),
                                                   benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_WriteGcode)->Arg(1 << 18)->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
