// Inverse and forward kinematics of a three-column linear delta, templated on the scalar; shared by host and firmware.
//
// Header-only, no heap, no exceptions, no Eigen, no standard library beyond <math.h>/<stdint.h>,
// so the same code compiles with avr-gcc, arm-none-eabi-gcc and the host compiler. Debian 12's avr-gcc is 5.4:
// C++14 at most (no nested namespace definitions, no inline variables, no if constexpr, no libstdc++).
//
// Frame (thesis §5.1, Fig. 5.2): the bed is the XY plane, origin at the middle, +Y through column A,
// Z up. A runner's position is its *drop*: how far its link joint is below the top platform.
#pragma once

#include <math.h>
#include <stdint.h>

namespace delta {
namespace portable {

namespace detail {
inline float sqrtT(float v) {
    return sqrtf(v);
}
inline double sqrtT(double v) {
    return sqrt(v);
}
inline float sinT(float v) {
    return sinf(v);
}
inline double sinT(double v) {
    return sin(v);
}
} // namespace detail

constexpr int kColumns = 3;

// One column's kinematic parameters and limits [mm, rad].
template <typename T> struct Column {
    T axisX = 0, axisY = 0; // column axis on the bed
    T heightMm = 0;         // H: from the bed up to the top platform (the zero of the drop)
    T linkMm = 0;           // L: ball joint centre to ball joint centre
    T effectorOffsetX = 0;  // the link's joint on the effector, relative to the effector centre
    T effectorOffsetY = 0;  //   (the thesis neglects it: 0)
    T minDropMm = 0;        // runner travel: the drop may go from minDrop ...
    T maxDropMm = 0;        //   ... to maxDrop
    T minTiltRad = 0;       // ball joint limits: the link's angle from vertical must lie in
    T maxTiltRad = 0;       //   [minTilt, maxTilt]
};

// The three columns plus the limits that concern the effector as a whole.
template <typename T> struct Geometry {
    Column<T> column[kColumns];
    T minZMm = 0;               // lowest effector Z (the bed, plus any tool clearance)
    T singularityMarginRad = 0; // links must stay at least this far from horizontal
};

// Why a pose is refused, in the order the checks run. Ok means reachable.
enum class Reach : uint8_t {
    Ok = 0,
    LinkCannotReach,   // horizontal distance from column to effector joint exceeds the link (negative radicand)
    RunnerAboveTravel, // drop < minDrop: the runner would have to go above its top limit
    RunnerBelowTravel, // drop > maxDrop: the runner would have to go below its bottom limit
    LinkTooSteep,      // link closer to vertical than minTilt
    LinkTooFlat,       // link further from vertical than maxTilt (the ball joint's limit)
    SingularityMargin, // link within singularityMargin of horizontal
    BelowBed,          // Z below minZ
};

inline const char* reachName(Reach r) {
    switch (r) {
    case Reach::Ok:
        return "reachable";
    case Reach::LinkCannotReach:
        return "link cannot reach";
    case Reach::RunnerAboveTravel:
        return "runner above its travel";
    case Reach::RunnerBelowTravel:
        return "runner below its travel";
    case Reach::LinkTooSteep:
        return "link too steep for its joint";
    case Reach::LinkTooFlat:
        return "link too flat for its joint";
    case Reach::SingularityMargin:
        return "within the singularity margin";
    case Reach::BelowBed:
        return "below the bed";
    }
    return "unknown";
}

// Horizontal offset from a column's axis to the effector joint of that column's links.
template <typename T> struct Radial { T dx, dy, r2; };

template <typename T> inline Radial<T> radial(const Column<T>& c, T x, T y) {
    const T dx = x + c.effectorOffsetX - c.axisX;
    const T dy = y + c.effectorOffsetY - c.axisY;
    return {dx, dy, dx * dx + dy * dy};
}

// Runner drop of one column for effector position (x, y, z); thesis eq. 5.8–5.10 generalised to
// per-column height, link and effector offset:  drop = H − sqrt(L² − (x+ex−cx)² − (y+ey−cy)²) − z.
// Returns false (drop untouched) where the link cannot reach.
template <typename T> inline bool columnDrop(const Column<T>& c, T x, T y, T z, T& drop) {
    const Radial<T> rad = radial(c, x, y);
    const T radicand = c.linkMm * c.linkMm - rad.r2;
    if (!(radicand >= T(0)))
        return false;
    drop = c.heightMm - detail::sqrtT(radicand) - z;
    return true;
}

// IK for all three columns. On failure returns the first column whose link cannot reach (0..2)
// in *failedColumn and false.
// The three radicands are formed first and tested together (no branch between the square
// roots), so the three roots overlap in the pipeline; written out per column (no loop, no array)
// so that everything stays in registers. The failing column is looked for only on the cold path.
template <typename T>
inline bool inverse(const Geometry<T>& g, T x, T y, T z, T drop[kColumns], int* failedColumn = nullptr) {
    const Column<T>& c0 = g.column[0];
    const Column<T>& c1 = g.column[1];
    const Column<T>& c2 = g.column[2];
    const T r0 = c0.linkMm * c0.linkMm - radial(c0, x, y).r2;
    const T r1 = c1.linkMm * c1.linkMm - radial(c1, x, y).r2;
    const T r2 = c2.linkMm * c2.linkMm - radial(c2, x, y).r2;
    // Non-short-circuit '&': one branch for the three (NaN compares false: refused too).
    if (!((r0 >= T(0)) & (r1 >= T(0)) & (r2 >= T(0)))) {
        if (failedColumn)
            *failedColumn = !(r0 >= T(0)) ? 0 : !(r1 >= T(0)) ? 1 : 2;
        return false;
    }
    drop[0] = c0.heightMm - detail::sqrtT(r0) - z;
    drop[1] = c1.heightMm - detail::sqrtT(r1) - z;
    drop[2] = c2.heightMm - detail::sqrtT(r2) - z;
    return true;
}

// Forward kinematics: effector position from the three drops, by trilateration of the three
// spheres centred on the runner joints (shifted by the effector offsets) with the link lengths as
// radii. Subtracting sphere 0 from spheres 1 and 2 gives two planes, linear in x, y, z; with the
// columns not collinear they give x and y as linear functions of z, and sphere 0 then gives a
// quadratic in z. Of its two roots (mirror images through the plane of the joints) the physical
// one is the lower: the effector hangs below its runners. Exact for unequal heights, links and
// any non-collinear layout.
template <typename T> struct ForwardSolver {
    // Constant per geometry: sphere centres in XY, and x, y as functions of the plane constants.
    T cx[kColumns], cy[kColumns], height[kColumns], link2[kColumns];
    T inv00, inv01, inv10, inv11; // inverse of the 2x2 XY coefficient matrix
    bool valid = false;           // false when the columns are collinear

    explicit ForwardSolver(const Geometry<T>& g) {
        for (int i = 0; i < kColumns; ++i) {
            const Column<T>& c = g.column[i];
            cx[i] = c.axisX - c.effectorOffsetX;
            cy[i] = c.axisY - c.effectorOffsetY;
            height[i] = c.heightMm;
            link2[i] = c.linkMm * c.linkMm;
        }
        const T a00 = T(2) * (cx[1] - cx[0]), a01 = T(2) * (cy[1] - cy[0]);
        const T a10 = T(2) * (cx[2] - cx[0]), a11 = T(2) * (cy[2] - cy[0]);
        const T det = a00 * a11 - a01 * a10;
        const T scale = (a00 * a00 + a01 * a01 + a10 * a10 + a11 * a11);
        valid = det * det > scale * scale * T(1e-12);
        if (!valid) {
            inv00 = inv01 = inv10 = inv11 = T(0);
            return;
        }
        inv00 = a11 / det;
        inv01 = -a01 / det;
        inv10 = -a10 / det;
        inv11 = a00 / det;
    }

    // Effector centre from the drops; false where the spheres do not meet (or geometry invalid).
    bool solve(const T drop[kColumns], T& x, T& y, T& z) const {
        if (!valid)
            return false;
        T h[kColumns], p2[kColumns];
        for (int i = 0; i < kColumns; ++i) {
            h[i] = height[i] - drop[i];
            p2[i] = cx[i] * cx[i] + cy[i] * cy[i] + h[i] * h[i];
        }
        // Plane i (i = 1, 2): 2(c_i − c_0)·p = |c_i|² − |c_0|² − (L_i² − L_0²), with p = (x, y, z).
        const T k1 = p2[1] - p2[0] - (link2[1] - link2[0]);
        const T k2 = p2[2] - p2[0] - (link2[2] - link2[0]);
        const T g1 = T(2) * (h[1] - h[0]);
        const T g2 = T(2) * (h[2] - h[0]);
        // [x y]ᵀ = inv · ([k1 k2]ᵀ − z [g1 g2]ᵀ) = (x0 + xz z, y0 + yz z)
        const T x0 = inv00 * k1 + inv01 * k2, xz = -(inv00 * g1 + inv01 * g2);
        const T y0 = inv10 * k1 + inv11 * k2, yz = -(inv10 * g1 + inv11 * g2);
        // Sphere 0: (x − cx0)² + (y − cy0)² + (z − h0)² = L0²  →  a z² + b z + c = 0
        const T ex = x0 - cx[0], ey = y0 - cy[0];
        const T a = xz * xz + yz * yz + T(1);
        const T b = T(2) * (ex * xz + ey * yz - h[0]);
        const T c = ex * ex + ey * ey + h[0] * h[0] - link2[0];
        const T disc = b * b - T(4) * a * c;
        if (!(disc >= T(0)))
            return false;
        z = (-b - detail::sqrtT(disc)) / (T(2) * a);
        x = x0 + xz * z;
        y = y0 + yz * z;
        return true;
    }
};

// Jacobian row of one column: d(drop)/d(x, y, z) at an effector position. The runner's drop rate
// is this row dotted with the effector velocity. Returns false where the link cannot reach or is
// horizontal (the row is unbounded: the singularity).
template <typename T> inline bool jacobianRow(const Column<T>& c, T x, T y, T row[3]) {
    const Radial<T> rad = radial(c, x, y);
    const T radicand = c.linkMm * c.linkMm - rad.r2;
    if (!(radicand > T(0)))
        return false;
    const T s = detail::sqrtT(radicand);
    // drop = H − s − z, ds/dx = −dx/s  →  d(drop)/dx = dx/s
    row[0] = rad.dx / s;
    row[1] = rad.dy / s;
    row[2] = T(-1);
    return true;
}

// Full reachability check of one pose: the first refusal and the column it concerns.
template <typename T> struct ReachResult {
    Reach reach = Reach::Ok;
    int column = -1;       // 0..2 for column-specific reasons, −1 otherwise
    T drop[kColumns] = {}; // valid where reach is not LinkCannotReach
};

template <typename T> inline ReachResult<T> checkPose(const Geometry<T>& g, T x, T y, T z) {
    ReachResult<T> out;
    for (int i = 0; i < kColumns; ++i) {
        const Column<T>& c = g.column[i];
        const Radial<T> rad = radial(c, x, y);
        const T l2 = c.linkMm * c.linkMm;
        const T radicand = l2 - rad.r2;
        if (!(radicand >= T(0))) {
            out.reach = Reach::LinkCannotReach;
            out.column = i;
            return out;
        }
        out.drop[i] = c.heightMm - detail::sqrtT(radicand) - z;
    }
    for (int i = 0; i < kColumns; ++i) {
        const Column<T>& c = g.column[i];
        if (out.drop[i] < c.minDropMm) {
            out.reach = Reach::RunnerAboveTravel;
            out.column = i;
            return out;
        }
        if (out.drop[i] > c.maxDropMm) {
            out.reach = Reach::RunnerBelowTravel;
            out.column = i;
            return out;
        }
    }
    for (int i = 0; i < kColumns; ++i) {
        const Column<T>& c = g.column[i];
        const Radial<T> rad = radial(c, x, y);
        const T l2 = c.linkMm * c.linkMm;
        // tilt from vertical: sin(tilt) = r / L, so compare r² with L² sin²(limit).
        const T sMin = detail::sinT(c.minTiltRad), sMax = detail::sinT(c.maxTiltRad);
        const T sSing = detail::sinT(T(1.5707963267948966) - g.singularityMarginRad);
        if (rad.r2 < l2 * sMin * sMin) {
            out.reach = Reach::LinkTooSteep;
            out.column = i;
            return out;
        }
        if (rad.r2 > l2 * sSing * sSing) {
            out.reach = Reach::SingularityMargin;
            out.column = i;
            return out;
        }
        if (rad.r2 > l2 * sMax * sMax) {
            out.reach = Reach::LinkTooFlat;
            out.column = i;
            return out;
        }
    }
    if (z < g.minZMm) {
        out.reach = Reach::BelowBed;
        return out;
    }
    return out;
}

} // namespace portable
} // namespace delta
