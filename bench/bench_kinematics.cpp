// Benchmark of the kinematics: scalar IK/FK call time, batched IK/FK throughput (poses/s, one thread) and workspace
// time.
#include "core/kinematics/batch.h"
#include "core/kinematics/kinematics.h"
#include "core/kinematics/workspace.h"

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

using namespace delta;

namespace {

constexpr std::size_t kPoses = 4096; // per batch: inputs and outputs stay in L2

template <typename T> struct Poses { std::vector<T> x, y, z, a, b, c; };

// Reachable poses of the prototype, with their drops.
template <typename T> const Poses<T>& poses() {
    static const Poses<T> p = [] {
        Poses<T> out;
        const Kinematics k(RobotProfile::thesisPrototype());
        std::mt19937_64 rng(1);
        std::uniform_real_distribution<double> xy(-80, 80), zz(0, 300);
        while (out.x.size() < kPoses) {
            const Eigen::Vector3d q(xy(rng), xy(rng), zz(rng));
            if (!k.check(q).ok())
                continue;
            const Drops d = *k.inverse(q);
            out.x.push_back(T(q.x()));
            out.y.push_back(T(q.y()));
            out.z.push_back(T(q.z()));
            out.a.push_back(T(d[0]));
            out.b.push_back(T(d[1]));
            out.c.push_back(T(d[2]));
        }
        return out;
    }();
    return p;
}

void scalarIkHost(benchmark::State& state) {
    const Kinematics k(RobotProfile::thesisPrototype());
    const Poses<double>& p = poses<double>();
    std::size_t i = 0;
    for (auto _ : state) {
        const auto d = k.inverse({p.x[i], p.y[i], p.z[i]});
        benchmark::DoNotOptimize(d);
        i = (i + 1) & (kPoses - 1);
    }
    state.SetItemsProcessed(state.iterations());
}

template <typename T> void scalarIkPortable(benchmark::State& state) {
    const auto g = RobotProfile::thesisPrototype().geometry<T>();
    const Poses<T>& p = poses<T>();
    std::size_t i = 0;
    for (auto _ : state) {
        T d[3];
        const bool ok = portable::inverse(g, p.x[i], p.y[i], p.z[i], d);
        benchmark::DoNotOptimize(ok);
        benchmark::DoNotOptimize(d);
        i = (i + 1) & (kPoses - 1);
    }
    state.SetItemsProcessed(state.iterations());
}

void scalarFkHost(benchmark::State& state) {
    const Kinematics k(RobotProfile::thesisPrototype());
    const Poses<double>& p = poses<double>();
    std::size_t i = 0;
    for (auto _ : state) {
        const auto q = k.forward({p.a[i], p.b[i], p.c[i]});
        benchmark::DoNotOptimize(q);
        i = (i + 1) & (kPoses - 1);
    }
    state.SetItemsProcessed(state.iterations());
}

template <typename T> void scalarFkPortable(benchmark::State& state) {
    const portable::ForwardSolver<T> fk(RobotProfile::thesisPrototype().geometry<T>());
    const Poses<T>& p = poses<T>();
    std::size_t i = 0;
    for (auto _ : state) {
        const T d[3] = {p.a[i], p.b[i], p.c[i]};
        T x = 0, y = 0, z = 0;
        const bool ok = fk.solve(d, x, y, z);
        benchmark::DoNotOptimize(ok);
        benchmark::DoNotOptimize(x);
        benchmark::DoNotOptimize(y);
        benchmark::DoNotOptimize(z);
        i = (i + 1) & (kPoses - 1);
    }
    state.SetItemsProcessed(state.iterations());
}

template <typename T> void batchIk(benchmark::State& state) {
    const BatchKinematics k(RobotProfile::thesisPrototype());
    const Poses<T>& p = poses<T>();
    std::vector<T> a(kPoses), b(kPoses), c(kPoses);
    for (auto _ : state) {
        const std::size_t bad = k.inverse(kPoses, p.x.data(), p.y.data(), p.z.data(), a.data(), b.data(), c.data());
        benchmark::DoNotOptimize(bad);
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(state.iterations() * std::int64_t(kPoses));
}

template <typename T> void batchFk(benchmark::State& state) {
    const BatchKinematics k(RobotProfile::thesisPrototype());
    const Poses<T>& p = poses<T>();
    std::vector<T> x(kPoses), y(kPoses), z(kPoses);
    for (auto _ : state) {
        const std::size_t bad = k.forward(kPoses, p.a.data(), p.b.data(), p.c.data(), x.data(), y.data(), z.data());
        benchmark::DoNotOptimize(bad);
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(state.iterations() * std::int64_t(kPoses));
}

void workspaceVolume(benchmark::State& state) {
    const RobotProfile p = RobotProfile::thesisPrototype();
    for (auto _ : state)
        benchmark::DoNotOptimize(computeWorkspace(p, double(state.range(0)), WorkspaceParts::VolumeOnly).volumeMm3);
    state.SetLabel("volume only, grid " + std::to_string(state.range(0)) + " mm");
}

void workspaceMesh(benchmark::State& state) {
    const RobotProfile p = RobotProfile::thesisPrototype();
    for (auto _ : state)
        benchmark::DoNotOptimize(
            computeWorkspace(p, double(state.range(0)), WorkspaceParts::VoxelsAndMesh).boundary.triangles.size());
    state.SetLabel("volume, voxels and boundary mesh, grid " + std::to_string(state.range(0)) + " mm");
}

void workspaceSliceZ100(benchmark::State& state) {
    const RobotProfile p = RobotProfile::thesisPrototype();
    for (auto _ : state)
        benchmark::DoNotOptimize(workspaceSlice(p, 100, 1.0).areaMm2);
    state.SetLabel("XY region at Z 100 mm, grid 1 mm");
}

void segmentCheck(benchmark::State& state) {
    const Kinematics k(RobotProfile::thesisPrototype());
    for (auto _ : state)
        benchmark::DoNotOptimize(k.checkSegment({50, 26, 329}, {-44, 29, 329}).t);
}

} // namespace

BENCHMARK(scalarIkHost)->Name("ik/scalar/Kinematics::inverse (double)");
BENCHMARK(scalarIkPortable<double>)->Name("ik/scalar/portable::inverse<double>");
BENCHMARK(scalarIkPortable<float>)->Name("ik/scalar/portable::inverse<float>");
BENCHMARK(batchIk<float>)->Name("ik/batch/float");
BENCHMARK(batchIk<double>)->Name("ik/batch/double");
BENCHMARK(scalarFkHost)->Name("fk/scalar/Kinematics::forward (double)");
BENCHMARK(scalarFkPortable<double>)->Name("fk/scalar/ForwardSolver<double>");
BENCHMARK(scalarFkPortable<float>)->Name("fk/scalar/ForwardSolver<float>");
BENCHMARK(batchFk<float>)->Name("fk/batch/float");
BENCHMARK(batchFk<double>)->Name("fk/batch/double");
BENCHMARK(segmentCheck)->Name("segment/checkSegment");
BENCHMARK(workspaceVolume)->Name("workspace/volume")->Arg(2)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(workspaceMesh)->Name("workspace/mesh")->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(workspaceSliceZ100)->Name("workspace/slice")->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
    benchmark::AddCustomContext("batch ISA (runtime dispatch)", BatchKinematics::isa());
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv))
        return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
