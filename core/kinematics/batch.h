// Batched IK and FK over structure-of-arrays inputs (float and double), vectorised, with runtime CPU dispatch (AVX-512,
// AVX2, SSE2).
//
// Same arithmetic, in the same order, as the portable scalar solvers (core/portable/delta_kinematics.h),
// so a batched result equals the scalar one bit for bit. Unreachable poses give NaN outputs (the
// square root of a negative radicand) instead of a branch; the functions return how many.
#pragma once

#include "core/profile/robot_profile.h"

#include <cstddef>

namespace delta {

class BatchKinematics {
public:
    explicit BatchKinematics(const RobotProfile& profile);

    // Drops of columns A, B, C for n effector positions (x[i], y[i], z[i]). Where a link cannot
    // reach, that pose's drops are NaN. Returns the number of such poses. Limits other than the
    // link's reach are not applied (see Kinematics::check).
    std::size_t inverse(std::size_t n, const float* x, const float* y, const float* z, float* dropA, float* dropB,
                        float* dropC) const;
    std::size_t inverse(std::size_t n, const double* x, const double* y, const double* z, double* dropA, double* dropB,
                        double* dropC) const;

    // Effector positions for n drop triples; NaN where the links cannot meet. Returns their number.
    std::size_t forward(std::size_t n, const float* dropA, const float* dropB, const float* dropC, float* x, float* y,
                        float* z) const;
    std::size_t forward(std::size_t n, const double* dropA, const double* dropB, const double* dropC, double* x,
                        double* y, double* z) const;

    // The instruction set the dispatcher picked on this CPU ("avx512f", "avx2" or "default").
    static const char* isa();

    // Per-geometry constants, in the scalar solvers' terms.
    template <typename T> struct Constants {
        T axisX[kColumnCount], axisY[kColumnCount], offsetX[kColumnCount], offsetY[kColumnCount];
        T height[kColumnCount], link[kColumnCount];
        T cx[kColumnCount], cy[kColumnCount], link2[kColumnCount]; // FK: sphere centres and radii²
        T inv00, inv01, inv10, inv11;
        bool fkValid;
    };

private:
    Constants<float> f_;
    Constants<double> d_;
};

} // namespace delta
