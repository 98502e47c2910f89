// Speed of the simulated robot: plant integration, the whole firmware-on-plant loop (real-time factor), and --instant
// move throughput; numbers in docs/deltasim.md.
#include "core/plant/plant.h"
#include "firmware/sim/simulated_robot.h"

#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

namespace {

// One simulated second of the plant alone (10000 sub-steps, three columns, FK every sub-step).
void plantSecond(benchmark::State& state) {
    delta::plant::Plant plant(delta::plant::Params::thesisPrototype());
    plant.setDriversEnabled(true);
    double sign = 1;
    for (auto _ : state) {
        for (int col = 0; col < 3; ++col)
            plant.setDuty(col, 0.6 * sign);
        sign = -sign;
        plant.advance(1.0);
        benchmark::DoNotOptimize(plant.dropMm(0));
    }
    state.counters["realtime_x"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(plantSecond)->Unit(benchmark::kMillisecond);

// One simulated second of firmware + simulator Hal + plant while homing (the runners moving).
void robotSecondHoming(benchmark::State& state) {
    delta::sim::SimulatedRobot robot;
    robot.write("G28\n");
    for (auto _ : state) {
        if (!robot.busy()) {
            robot.write("G28\n");
            robot.advance(0.001);
        }
        robot.advance(1.0);
        benchmark::DoNotOptimize(robot.readAll());
    }
    state.counters["realtime_x"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(robotSecondHoming)->Unit(benchmark::kMillisecond);

// --instant: G1 lines sent one at a time, each waited for until its ok; then M400.
void instantMoves(benchmark::State& state) {
    delta::sim::SimConfig config;
    config.instantMotion = true;
    delta::sim::SimulatedRobot robot(config);
    auto waitOk = [&robot]() {
        std::string out;
        while (out.find("ok") == std::string::npos) {
            robot.advance(0.001);
            out += robot.readAll();
        }
    };
    robot.write("G28\n");
    waitOk();
    int k = 0;
    for (auto _ : state) {
        char line[64];
        std::snprintf(line, sizeof line, "G1 X%d Y%d Z100 F6000\n", (k % 20) - 10, (k % 7) - 3);
        ++k;
        robot.write(line);
        waitOk();
    }
    robot.write("M400\n");
    waitOk();
    state.counters["moves_per_s"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(instantMoves)->Unit(benchmark::kMicrosecond);

} // namespace

BENCHMARK_MAIN();
