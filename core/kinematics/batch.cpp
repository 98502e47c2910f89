// Batched IK/FK kernels: plain loops over structure-of-arrays that GCC vectorises, cloned per ISA and picked at load
// time.
//
// Built with -O3 -fno-math-errno (a vector sqrt needs no errno) and -ffp-contract=off (no fused
// multiply-add, so the results equal the portable scalar solvers' bit for bit); see CMakeLists.txt.
#include "core/kinematics/batch.h"

#include <cmath>
#include <limits>

#if defined(__GNUC__) && defined(__x86_64__) && defined(__linux__) && !defined(__clang__)
#define DELTA_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#define DELTA_HAS_CLONES 1
#else
#define DELTA_CLONES
#define DELTA_HAS_CLONES 0
#endif

namespace delta {

namespace {

template <typename T> BatchKinematics::Constants<T> makeConstants(const RobotProfile& p) {
    const portable::Geometry<T> g = p.geometry<T>();
    const portable::ForwardSolver<T> fk(g);
    BatchKinematics::Constants<T> k{};
    for (int i = 0; i < kColumnCount; ++i) {
        const portable::Column<T>& c = g.column[i];
        k.axisX[i] = c.axisX;
        k.axisY[i] = c.axisY;
        k.offsetX[i] = c.effectorOffsetX;
        k.offsetY[i] = c.effectorOffsetY;
        k.height[i] = c.heightMm;
        k.link[i] = c.linkMm;
        k.cx[i] = fk.cx[i];
        k.cy[i] = fk.cy[i];
        k.link2[i] = fk.link2[i];
    }
    k.inv00 = fk.inv00;
    k.inv01 = fk.inv01;
    k.inv10 = fk.inv10;
    k.inv11 = fk.inv11;
    k.fkValid = fk.valid;
    return k;
}

// One column of portable::columnDrop, with the reach test left to the NaN of sqrt.
template <typename T> inline T drop(const BatchKinematics::Constants<T>& k, int c, T x, T y, T z, bool& bad) {
    const T dx = x + k.offsetX[c] - k.axisX[c];
    const T dy = y + k.offsetY[c] - k.axisY[c];
    const T radicand = k.link[c] * k.link[c] - (dx * dx + dy * dy);
    bad |= !(radicand >= T(0));
    return k.height[c] - std::sqrt(radicand) - z;
}

template <typename T>
inline std::size_t inverseLoop(const BatchKinematics::Constants<T>& k, std::size_t n, const T* __restrict x,
                               const T* __restrict y, const T* __restrict z, T* __restrict a, T* __restrict b,
                               T* __restrict c) {
    std::size_t bad = 0;
    for (std::size_t i = 0; i < n; ++i) {
        bool miss = false;
        a[i] = drop(k, 0, x[i], y[i], z[i], miss);
        b[i] = drop(k, 1, x[i], y[i], z[i], miss);
        c[i] = drop(k, 2, x[i], y[i], z[i], miss);
        bad += miss;
    }
    return bad;
}

// portable::ForwardSolver::solve, expression for expression, without branches.
template <typename T>
inline std::size_t forwardLoop(const BatchKinematics::Constants<T>& k, std::size_t n, const T* __restrict da,
                               const T* __restrict db, const T* __restrict dc, T* __restrict ox, T* __restrict oy,
                               T* __restrict oz) {
    std::size_t bad = 0;
    const T q0 = k.cx[0] * k.cx[0] + k.cy[0] * k.cy[0], q1 = k.cx[1] * k.cx[1] + k.cy[1] * k.cy[1],
            q2 = k.cx[2] * k.cx[2] + k.cy[2] * k.cy[2];
    const T dl1 = k.link2[1] - k.link2[0], dl2 = k.link2[2] - k.link2[0];
    for (std::size_t i = 0; i < n; ++i) {
        const T h0 = k.height[0] - da[i], h1 = k.height[1] - db[i], h2 = k.height[2] - dc[i];
        const T p0 = q0 + h0 * h0, p1 = q1 + h1 * h1, p2 = q2 + h2 * h2;
        const T k1 = p1 - p0 - dl1;
        const T k2 = p2 - p0 - dl2;
        const T g1 = T(2) * (h1 - h0);
        const T g2 = T(2) * (h2 - h0);
        const T x0 = k.inv00 * k1 + k.inv01 * k2, xz = -(k.inv00 * g1 + k.inv01 * g2);
        const T y0 = k.inv10 * k1 + k.inv11 * k2, yz = -(k.inv10 * g1 + k.inv11 * g2);
        const T ex = x0 - k.cx[0], ey = y0 - k.cy[0];
        const T qa = xz * xz + yz * yz + T(1);
        const T qb = T(2) * (ex * xz + ey * yz - h0);
        const T qc = ex * ex + ey * ey + h0 * h0 - k.link2[0];
        const T disc = qb * qb - T(4) * qa * qc;
        bad += !(disc >= T(0));
        const T zz = (-qb - std::sqrt(disc)) / (T(2) * qa);
        ox[i] = x0 + xz * zz;
        oy[i] = y0 + yz * zz;
        oz[i] = zz;
    }
    return bad;
}

DELTA_CLONES std::size_t inverseF(const BatchKinematics::Constants<float>& k, std::size_t n, const float* x,
                                  const float* y, const float* z, float* a, float* b, float* c) {
    return inverseLoop(k, n, x, y, z, a, b, c);
}
DELTA_CLONES std::size_t inverseD(const BatchKinematics::Constants<double>& k, std::size_t n, const double* x,
                                  const double* y, const double* z, double* a, double* b, double* c) {
    return inverseLoop(k, n, x, y, z, a, b, c);
}
DELTA_CLONES std::size_t forwardF(const BatchKinematics::Constants<float>& k, std::size_t n, const float* a,
                                  const float* b, const float* c, float* x, float* y, float* z) {
    return forwardLoop(k, n, a, b, c, x, y, z);
}
DELTA_CLONES std::size_t forwardD(const BatchKinematics::Constants<double>& k, std::size_t n, const double* a,
                                  const double* b, const double* c, double* x, double* y, double* z) {
    return forwardLoop(k, n, a, b, c, x, y, z);
}

template <typename T> std::size_t fillNaN(std::size_t n, T* x, T* y, T* z) {
    for (std::size_t i = 0; i < n; ++i)
        x[i] = y[i] = z[i] = std::numeric_limits<T>::quiet_NaN();
    return n;
}

} // namespace

BatchKinematics::BatchKinematics(const RobotProfile& profile)
    : f_(makeConstants<float>(profile)), d_(makeConstants<double>(profile)) {}

std::size_t BatchKinematics::inverse(std::size_t n, const float* x, const float* y, const float* z, float* a, float* b,
                                     float* c) const {
    return inverseF(f_, n, x, y, z, a, b, c);
}
std::size_t BatchKinematics::inverse(std::size_t n, const double* x, const double* y, const double* z, double* a,
                                     double* b, double* c) const {
    return inverseD(d_, n, x, y, z, a, b, c);
}
std::size_t BatchKinematics::forward(std::size_t n, const float* a, const float* b, const float* c, float* x, float* y,
                                     float* z) const {
    return f_.fkValid ? forwardF(f_, n, a, b, c, x, y, z) : fillNaN(n, x, y, z);
}
std::size_t BatchKinematics::forward(std::size_t n, const double* a, const double* b, const double* c, double* x,
                                     double* y, double* z) const {
    return d_.fkValid ? forwardD(d_, n, a, b, c, x, y, z) : fillNaN(n, x, y, z);
}

const char* BatchKinematics::isa() {
#if DELTA_HAS_CLONES
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f"))
        return "avx512f";
    if (__builtin_cpu_supports("avx2"))
        return "avx2";
#endif
    return "default";
}

} // namespace delta
