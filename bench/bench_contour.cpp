// Benchmark of the contour error (core/analysis/contour_error.h): a 10-minute job's 200 Hz trace (120 000
// samples) against a 10 000-segment drawing path.
#include "core/analysis/contour_error.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

// A spiral of 10 000 G1 chords (0.25 to 10 mm long, 2.9° turns), and samples along it with ±0.05 mm noise,
// evenly spaced in arc length (the trace of a job that moves at constant speed).
struct Job {
    delta::Program program;
    std::vector<delta::TraceSample> trace;
};

Job makeJob(int segments, int samples) {
    Job job;
    std::vector<Eigen::Vector3d> v;
    for (int i = 0; i <= segments; ++i) {
        const double a = 0.05 * i, r = 5 + 0.02 * i;
        v.emplace_back(r * std::cos(a), r * std::sin(a), 0);
    }
    job.program.startMm = v.front();
    for (int i = 1; i <= segments; ++i)
        job.program.steps.push_back(delta::Step::move(v[i], 50, false, static_cast<std::uint32_t>(i)));
    std::vector<double> at{0};
    for (int i = 1; i <= segments; ++i)
        at.push_back(at.back() + (v[i] - v[i - 1]).norm());
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> noise(-0.05, 0.05);
    std::size_t k = 1;
    for (int s = 0; s < samples; ++s) {
        const double d = at.back() * s / (samples - 1);
        while (k < at.size() - 1 && at[k] < d)
            ++k;
        const double t = (d - at[k - 1]) / (at[k] - at[k - 1]);
        const Eigen::Vector3d p =
            v[k - 1] + t * (v[k] - v[k - 1]) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
        job.trace.push_back({0.005 * s, p});
    }
    return job;
}

void BM_ContourError(benchmark::State& state) {
    const Job job = makeJob(static_cast<int>(state.range(1)), static_cast<int>(state.range(0)));
    std::size_t relocations = 0;
    for (auto _ : state) {
        delta::ContourResult r = delta::contourError(job.program, job.trace);
        benchmark::DoNotOptimize(r.report->all.maxMm);
        relocations = r.report->relocations;
    }
    state.counters["relocations"] = static_cast<double>(relocations);
    state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_ContourError)->Args({120000, 10000})->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
